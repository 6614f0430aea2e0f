// The ROM side of a download: the S-loader state machine and the word
// commands in front of the letter-command emulator (tools/sim/pil).
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "khep/pil/rom.hpp"
#include "khep/pil/sloader.hpp"
#include "khep/srec.hpp"

// CMocka last: its fail() macro clashes with <ios>.
#include "cmocka_cpp.hpp"

namespace {

using khep::pil::LoaderState;
using khep::pil::Rom;
using khep::pil::RomEvent;
using khep::pil::RomMode;
using khep::pil::SLoader;

std::vector<uint8_t> Bytes(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + i * 7);
  return v;
}

// A download stream: S0, data records of 16 bytes from addr, an S5, the end
// record; each record followed by sep.
std::string Stream(uint32_t addr, const std::vector<uint8_t>& data, int type, uint32_t entry,
                   const std::string& sep = "\n") {
  std::string s = khep::srec::FormatRecord(0, 0, reinterpret_cast<const uint8_t*>("test"), 4) + sep;
  size_t n = 0;
  for (size_t off = 0; off < data.size(); off += 16, ++n) {
    const size_t k = std::min<size_t>(16, data.size() - off);
    s += khep::srec::FormatRecord(type, addr + static_cast<uint32_t>(off), data.data() + off, k) +
         sep;
  }
  s += khep::srec::FormatRecord(5, static_cast<uint32_t>(n), nullptr, 0) + sep;
  s += khep::srec::FormatRecord(khep::srec::EndTypeFor(type), entry, nullptr, 0) + sep;
  return s;
}

size_t FeedAll(SLoader* l, const std::string& s) {
  return l->Feed(reinterpret_cast<const uint8_t*>(s.data()), s.size());
}

std::string Lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'F') c = static_cast<char>(c - 'A' + 'a');
  return s;
}

void CheckImage(const khep::srec::Image& img, uint32_t addr, const std::vector<uint8_t>& data) {
  assert_int_equal(img.segments().size(), 1);
  assert_int_equal(img.segments()[0].address, addr);
  assert_true(img.segments()[0].bytes == data);
}

void test_good_stream_each_type_and_case(void** state) {
  (void)state;
  const std::vector<uint8_t> data = Bytes(100, 3);
  for (int type = 1; type <= 3; ++type) {
    // S1 addresses are 16 bits: only S2/S3 reach user RAM; S1 uses the
    // offset rule below.
    if (type == 1) continue;
    for (int lower = 0; lower <= 1; ++lower) {
      for (const char* sep : {"\n", "\r\n", ""}) {
        SLoader l;
        l.Start();
        std::string out = l.TakeOutput();
        assert_string_equal(out.c_str(), "S format Motorola loader mode\r\n");
        std::string s = Stream(0x108000, data, type, 0x108000, sep);
        if (lower) s = Lower(s);
        // Everything up to the end record's last digit: its line end stays.
        assert_int_equal(FeedAll(&l, "junk before\r\n" + s), 13 + s.size() - strlen(sep));
        assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kDone));
        assert_string_equal(l.TakeOutput().c_str(), "S: download terminated\r\n");
        CheckImage(l.image(), 0x108000, data);
        assert_true(l.image().entry.has_value());
        assert_int_equal(*l.image().entry, 0x108000);
        assert_int_equal(l.data_bytes(), data.size());
      }
    }
  }
}

void test_offset_rule_is_optional(void** state) {
  (void)state;
  const std::vector<uint8_t> data = Bytes(20, 9);
  const std::string s = Stream(0x0100, data, 1, 0x0100);
  SLoader strict;
  strict.Start();
  (void)strict.TakeOutput();
  FeedAll(&strict, s);
  assert_int_equal(static_cast<int>(strict.state()), static_cast<int>(LoaderState::kFailed));
  assert_string_equal(strict.TakeOutput().c_str(), "S: out of memory\r\n");

  khep::pil::LoaderConfig c;
  c.offset_low_addresses = true;  // uKOS (sheet 8.3)
  SLoader ukos(c);
  ukos.Start();
  FeedAll(&ukos, s);
  assert_int_equal(static_cast<int>(ukos.state()), static_cast<int>(LoaderState::kDone));
  CheckImage(ukos.image(), 0x108100, data);
  assert_int_equal(*ukos.image().entry, 0x108100);
}

void test_bad_checksum(void** state) {
  (void)state;
  std::string s = Stream(0x108000, Bytes(64, 1), 3, 0x108000);
  // Corrupt the checksum of the third data record (line 4 of the stream).
  size_t p = 0;
  for (int line = 0; line < 4; ++line) p = s.find('\n', p) + 1;
  const size_t cks = p - 2;  // the last checksum digit of line 4
  s[cks] = s[cks] == '0' ? '1' : '0';
  SLoader l;
  l.Start();
  (void)l.TakeOutput();
  const size_t used = FeedAll(&l, s);
  assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kFailed));
  assert_int_equal(used, cks + 1);  // stops right after the bad record
  assert_string_equal(l.TakeOutput().c_str(), "S: wrong checksum\r\n");
  assert_int_equal(static_cast<int>(l.error()), static_cast<int>(khep::srec::Error::kBadChecksum));
  assert_false(l.image().entry.has_value());
  // Nothing more is consumed: the rest goes back to protocol mode.
  assert_int_equal(FeedAll(&l, "S30500"), 0);
}

void test_out_of_range_data_and_entry(void** state) {
  (void)state;
  for (uint32_t addr : {0x107FF0u, 0x13FFF8u, 0x200000u}) {
    SLoader l;
    l.Start();
    (void)l.TakeOutput();
    FeedAll(&l, Stream(addr, Bytes(16, 2), 3, 0x108000));
    assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kFailed));
    assert_string_equal(l.TakeOutput().c_str(), "S: out of memory\r\n");
    assert_int_equal(static_cast<int>(l.error()),
                     static_cast<int>(khep::srec::Error::kAddressRange));
  }
  // The last byte of user RAM is fine; one past it is not.
  SLoader edge;
  edge.Start();
  FeedAll(&edge, Stream(0x13FFF0, Bytes(16, 2), 3, 0x13FFF0));
  assert_int_equal(static_cast<int>(edge.state()), static_cast<int>(LoaderState::kDone));
  SLoader entry;
  entry.Start();
  (void)entry.TakeOutput();
  FeedAll(&entry, Stream(0x108000, Bytes(16, 2), 3, 0x00000400));
  assert_int_equal(static_cast<int>(entry.state()), static_cast<int>(LoaderState::kFailed));
  assert_int_equal(static_cast<int>(entry.error()),
                   static_cast<int>(khep::srec::Error::kEntryRange));
  assert_string_equal(entry.TakeOutput().c_str(), "S: out of memory\r\n");
}

void test_missing_end_record_never_finishes(void** state) {
  (void)state;
  std::string s = Stream(0x108000, Bytes(48, 5), 3, 0x108000);
  s = s.substr(0, s.rfind("S7"));
  SLoader l;
  l.Start();
  (void)l.TakeOutput();
  assert_int_equal(FeedAll(&l, s), s.size());
  assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kLoading));
  assert_false(l.has_output());
  assert_false(l.image().entry.has_value());
  assert_int_equal(l.data_bytes(), 48);
}

void test_bad_record_cut_short(void** state) {
  (void)state;
  SLoader l;
  l.Start();
  (void)l.TakeOutput();
  FeedAll(&l, "S31500108000600000\nS705001080006A\n");
  assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kFailed));
  assert_string_equal(l.TakeOutput().c_str(), "S: bad record\r\n");
  // Unknown types (uKOS skips them) and S4 do not fail a download.
  SLoader k;
  k.Start();
  (void)k.TakeOutput();
  FeedAll(&k, "SX S4 S: " + Stream(0x108000, Bytes(4, 1), 3, 0x108000));
  assert_int_equal(static_cast<int>(k.state()), static_cast<int>(LoaderState::kDone));
}

void test_bytes_after_end_record_are_not_consumed(void** state) {
  (void)state;
  const std::string tail = "\nHELLO\xAA\x01";
  const std::string s = Stream(0x108000, Bytes(32, 4), 3, 0x108000, "");
  SLoader l;
  l.Start();
  const std::string all = s + tail;
  const size_t used = FeedAll(&l, all);
  assert_int_equal(used, s.size());
  assert_true(all.substr(used) == tail);
  assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kDone));
}

void test_overlap_overwrites(void** state) {
  (void)state;
  const std::vector<uint8_t> a(8, 0x11), b(4, 0x22);
  std::string s = khep::srec::FormatRecord(3, 0x108000, a.data(), a.size()) + "\n" +
                  khep::srec::FormatRecord(3, 0x108002, b.data(), b.size()) + "\n" +
                  khep::srec::FormatRecord(7, 0x108000, nullptr, 0) + "\n";
  SLoader l;
  l.Start();
  FeedAll(&l, s);
  assert_int_equal(static_cast<int>(l.state()), static_cast<int>(LoaderState::kDone));
  const std::vector<uint8_t> want = {0x11, 0x11, 0x22, 0x22, 0x22, 0x22, 0x11, 0x11};
  CheckImage(l.image(), 0x108000, want);
}

// ---- Rom: word commands in front of a letter-command emulator ----

// The letter emulator's stand-in: "reply" for every non-empty line.
struct RomFixture {
  std::string forwarded;  // bytes the letter emulator received
  std::string line;
  int restarts = 0;
  Rom rom{khep::pil::LoaderConfig{}, [this](uint8_t b) {
            forwarded.push_back(static_cast<char>(b));
            if (b != '\n') {
              line.push_back(static_cast<char>(b));
              return std::string();
            }
            const bool empty = line.empty();
            line.clear();
            return empty ? std::string() : std::string("reply\r\n");
          }};
  std::string out;
  RomEvent Send(const std::string& s, size_t* consumed = nullptr) {
    RomEvent last = RomEvent::kNone;
    size_t i = 0;
    for (; i < s.size(); ++i) {
      if (rom.mode() == RomMode::kRunning) break;
      const RomEvent e = rom.Feed(static_cast<uint8_t>(s[i]));
      if (e == RomEvent::kRestart) restarts++;
      if (e != RomEvent::kNone) last = e;
    }
    if (consumed) *consumed = i;
    uint8_t buf[256];
    size_t n;
    while ((n = rom.PopTx(buf, sizeof(buf))) > 0) out.append(reinterpret_cast<char*>(buf), n);
    return last;
  }
};

void test_rom_forwards_letter_commands(void** state) {
  (void)state;
  RomFixture f;
  f.Send("D,5,5\nB\n\n");
  assert_string_equal(f.forwarded.c_str(), "D,5,5\nB\n\n");
  assert_string_equal(f.out.c_str(), "reply\r\nreply\r\n");
  assert_int_equal(static_cast<int>(f.rom.mode()), static_cast<int>(RomMode::kProtocol));
  f.out.clear();
  f.Send("list\n");
  assert_true(f.out.find("run sloader\r\n") != std::string::npos);
  assert_true(f.out.find("run user-flash\r\n") != std::string::npos);
  assert_true(f.forwarded.find("list") == std::string::npos);
  f.Send("restart\n");
  assert_int_equal(f.restarts, 1);
}

void test_rom_run_sloader_starts_and_keeps_tail(void** state) {
  (void)state;
  RomFixture f;
  const std::vector<uint8_t> data = Bytes(40, 8);
  const std::string tail = "after";
  size_t used = 0;
  const std::string s = "run sloader\n" + Stream(0x108000, data, 3, 0x108000) + tail;
  const RomEvent e = f.Send(s, &used);
  assert_int_equal(static_cast<int>(e), static_cast<int>(RomEvent::kStart));
  assert_int_equal(static_cast<int>(f.rom.mode()), static_cast<int>(RomMode::kRunning));
  assert_true(s.substr(used) == "\n" + tail);  // the end record's LF too
  assert_string_equal(f.out.c_str(), "S format Motorola loader mode\r\nS: download terminated\r\n");
  const khep::srec::Image img = f.rom.TakeProgram();
  CheckImage(img, 0x108000, data);
  assert_int_equal(*img.entry, 0x108000);
  assert_true(f.forwarded.empty());
  // In kRunning the ROM takes nothing.
  assert_int_equal(static_cast<int>(f.rom.Feed('x')), static_cast<int>(RomEvent::kNone));
  assert_false(f.rom.consumed());
}

void test_rom_loader_error_returns_to_protocol(void** state) {
  (void)state;
  RomFixture f;
  std::string s = Stream(0x300000, Bytes(16, 1), 3, 0x108000);
  const RomEvent e = f.Send("run sloader\r\n" + s + "B\n");
  assert_int_equal(static_cast<int>(e), static_cast<int>(RomEvent::kNone));
  assert_int_equal(static_cast<int>(f.rom.mode()), static_cast<int>(RomMode::kProtocol));
  assert_true(f.out.find("S: out of memory\r\n") != std::string::npos);
  assert_true(f.out.find("S: download terminated") == std::string::npos);
  // The rest of the stream went to the letter emulator, the B included.
  assert_true(f.forwarded.find("B\n") != std::string::npos);
}

void test_rom_flash_route(void** state) {
  (void)state;
  RomFixture f;
  const std::vector<uint8_t> data = Bytes(33, 6);
  f.Send("run user-flash\n");
  assert_true(f.out.find("no program in flash\r\n") != std::string::npos);
  f.out.clear();
  f.Send("sfill\n" + Stream(0x108000, data, 3, 0x108000));
  assert_string_equal(f.out.c_str(), "S format Motorola loader mode\r\nS: download terminated\r\n");
  assert_int_equal(static_cast<int>(f.rom.mode()), static_cast<int>(RomMode::kProtocol));
  assert_false(f.rom.flash_has_program());  // not yet written
  f.Send("flash E\nflash W\n");
  assert_true(f.rom.flash_has_program());
  const RomEvent e = f.Send("run user-flash\n");
  assert_int_equal(static_cast<int>(e), static_cast<int>(RomEvent::kStart));
  CheckImage(f.rom.TakeProgram(), 0x108000, data);
  // The flash survives a reset; erase empties it.
  f.rom.Reset();
  f.Send("flash E\nrun user-flash\n");
  assert_false(f.rom.flash_has_program());
  assert_true(f.out.find("no program in flash") != std::string::npos);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_good_stream_each_type_and_case),
      cmocka_unit_test(test_offset_rule_is_optional),
      cmocka_unit_test(test_bad_checksum),
      cmocka_unit_test(test_out_of_range_data_and_entry),
      cmocka_unit_test(test_missing_end_record_never_finishes),
      cmocka_unit_test(test_bad_record_cut_short),
      cmocka_unit_test(test_bytes_after_end_record_are_not_consumed),
      cmocka_unit_test(test_overlap_overwrites),
      cmocka_unit_test(test_rom_forwards_letter_commands),
      cmocka_unit_test(test_rom_run_sloader_starts_and_keeps_tail),
      cmocka_unit_test(test_rom_loader_error_returns_to_protocol),
      cmocka_unit_test(test_rom_flash_route),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
