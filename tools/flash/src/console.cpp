// Terminal output of khep-flash (see console.hpp).
#include "console.hpp"

#include <cstdio>

namespace khep::flash {
namespace {

std::string Kb(size_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", static_cast<double>(bytes) / 1000.0);
  return buf;
}

}  // namespace

std::string FormatProgress(const Progress& p) {
  std::string s = std::to_string(p.records_done) + "/" + std::to_string(p.records_total) +
                  " records, " + Kb(p.bytes_done) + "/" + Kb(p.bytes_total) + " kB, ";
  if (p.elapsed_us < 50000 || p.bytes_done == 0) return s + "-- kB/s, ETA --";
  const double rate = static_cast<double>(p.bytes_done) * 1e6 / static_cast<double>(p.elapsed_us);
  const double eta = static_cast<double>(p.bytes_total - p.bytes_done) / rate;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f kB/s, ETA %.1f s", rate / 1000.0, eta);
  return s + buf;
}

std::string FormatBar(const Progress& p, int width) {
  const int filled =
      p.bytes_total ? static_cast<int>(static_cast<uint64_t>(width) * p.bytes_done / p.bytes_total)
                    : width;
  std::string bar = "[";
  for (int i = 0; i < width; i++) bar.push_back(i < filled ? '#' : '.');
  return bar + "] " + FormatProgress(p);
}

void ConsoleObserver::ClearBar() {
  if (bar_shown_) {
    out_ << "\r\033[K";
    bar_shown_ = false;
  }
}

void ConsoleObserver::OnNote(const std::string& text) {
  if (quiet_) return;
  ClearBar();
  out_ << text << "\n" << std::flush;
}

void ConsoleObserver::OnRobotLine(const std::string& line) {
  ClearBar();
  out_ << "robot: " << line << "\n" << std::flush;
}

void ConsoleObserver::OnProgress(const Progress& p) {
  last_ = p;
  if (quiet_) return;
  const bool last = p.records_done == p.records_total;
  if (tty_) {
    if (!last && p.elapsed_us - last_draw_us_ < 100000 && last_draw_us_ != 0) return;
    last_draw_us_ = p.elapsed_us ? p.elapsed_us : 1;
    out_ << "\r\033[K" << FormatBar(p, 30) << std::flush;
    bar_shown_ = true;
    return;
  }
  const int decile = p.bytes_total ? static_cast<int>(10 * p.bytes_done / p.bytes_total) : 10;
  if (decile == last_decile_) return;
  last_decile_ = decile;
  out_ << "progress: " << decile * 10 << " % " << FormatProgress(p) << "\n" << std::flush;
}

void ConsoleObserver::Finish() {
  if (bar_shown_) {
    out_ << "\n" << std::flush;
    bar_shown_ = false;
  }
}

}  // namespace khep::flash
