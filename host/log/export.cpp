#include "khep/log/export.hpp"

#include <cmath>
#include <cstdio>

#include "khep/link/record.hpp"

namespace khep::log {

void WriteTumLine(std::ostream& out, uint64_t t_ms, int32_t x_um, int32_t y_um, uint16_t heading) {
  // Half the heading as an angle: qz = sin(theta / 2), qw = cos(theta / 2).
  const double half = static_cast<double>(heading) * (M_PI / 65536.0);
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%llu.%03u %.6f %.6f 0 0 0 %.9f %.9f\n",
                static_cast<unsigned long long>(t_ms / 1000u), static_cast<unsigned>(t_ms % 1000u),
                static_cast<double>(x_um) * 1e-6, static_cast<double>(y_um) * 1e-6, std::sin(half),
                std::cos(half));
  out << buf;
}

uint64_t ExportTelemetryCsv(KlogReader& reader, std::ostream& out) {
  reader.Rewind();
  link::RecordAssembler assembler;
  out << "t_ms,left_pulses,right_pulses";
  for (unsigned i = 0; i < KHEP_IR_COUNT; i++) {
    out << ",ir" << i;
  }
  out << ",x_um,y_um,heading,status,stock\n";
  uint64_t rows = 0;
  while (std::optional<link::Record> r = reader.Next()) {
    std::optional<link::LinkEvent> e = assembler.Assemble(*r);
    const auto* rx = e ? std::get_if<link::Received>(&*e) : nullptr;
    const auto* t = rx ? std::get_if<::khep_telemetry>(&rx->message) : nullptr;
    if (!t) {
      continue;
    }
    out << t->t_ms << ',' << t->left_pulses << ',' << t->right_pulses;
    for (unsigned i = 0; i < KHEP_IR_COUNT; i++) {
      out << ',' << t->ir[i];
    }
    out << ',' << t->x_um << ',' << t->y_um << ',' << t->heading << ',' << t->status << ','
        << (rx->stock ? 1 : 0) << '\n';
    rows++;
  }
  return rows;
}

uint64_t ExportFirmwareTum(KlogReader& reader, std::ostream& out) {
  reader.Rewind();
  link::RecordAssembler assembler;
  uint64_t n = 0;
  while (std::optional<link::Record> r = reader.Next()) {
    std::optional<link::LinkEvent> e = assembler.Assemble(*r);
    const auto* rx = e ? std::get_if<link::Received>(&*e) : nullptr;
    const auto* t = rx ? std::get_if<::khep_telemetry>(&rx->message) : nullptr;
    if (!t || rx->stock) {
      continue;
    }
    WriteTumLine(out, t->t_ms, t->x_um, t->y_um, t->heading);
    n++;
  }
  return n;
}

}  // namespace khep::log
