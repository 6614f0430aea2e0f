// The C++ protocol wrapper (host/link/include/khep/link/protocol.hpp) against every packet
// fixture: it delivers the frames and counters MANIFEST.txt lists, decodes
// each frame into the fields the fixture's .txt shows, re-encodes it byte
// for byte, and agrees with the C codec (parser, unpack/pack, encoder).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "khep/link/protocol.hpp"

// CMocka last: its fail() macro would break the iostream headers.
#include "cmocka_cpp.hpp"

namespace {

using khep::link::Decode;
using khep::link::Encode;
using khep::link::FrameDecoder;
using khep::link::Message;

struct ManifestEntry {
  std::string file;
  std::string kind;
  unsigned frames = 0;
  std::vector<unsigned> ids;
  unsigned ok = 0, bad_crc = 0, bad_len = 0, unknown_id = 0, seq_gaps = 0, skipped = 0;
};

std::vector<uint8_t> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
}

std::vector<ManifestEntry> LoadManifest() {
  std::ifstream in("fixtures/packets/MANIFEST.txt");
  std::vector<ManifestEntry> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    ManifestEntry e;
    ss >> e.file >> e.kind;
    std::string kv;
    while (ss >> kv) {
      size_t eq = kv.find('=');
      std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
      if (k == "ids") {
        if (v != "-") {
          std::istringstream ids(v);
          std::string id;
          while (std::getline(ids, id, ',')) e.ids.push_back(std::stoul(id, nullptr, 16));
        }
        continue;
      }
      unsigned n = static_cast<unsigned>(std::stoul(v));
      if (k == "frames")
        e.frames = n;
      else if (k == "ok")
        e.ok = n;
      else if (k == "bad_crc")
        e.bad_crc = n;
      else if (k == "bad_len")
        e.bad_len = n;
      else if (k == "unknown_id")
        e.unknown_id = n;
      else if (k == "seq_gaps")
        e.seq_gaps = n;
      else if (k == "skipped")
        e.skipped = n;
    }
    out.push_back(e);
  }
  return out;
}

// The "payload:" section of a fixture's .txt: field name -> values.
std::vector<std::pair<std::string, std::vector<int64_t>>> TxtFields(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::pair<std::string, std::vector<int64_t>>> out;
  std::string line;
  bool in_payload = false;
  while (std::getline(in, line)) {
    if (line == "payload:") {
      in_payload = true;
      continue;
    }
    if (!in_payload) continue;
    if (line.size() < 2 || line[0] != ' ') break;
    std::istringstream ss(line);
    std::string name, type;
    ss >> name >> type;
    size_t bracket = name.find('[');
    if (bracket != std::string::npos) name = name.substr(0, bracket);
    std::vector<int64_t> values;
    if (type == "char") {
      size_t q1 = line.find('"'), q2 = line.rfind('"');
      for (size_t i = q1 + 1; i < q2; i++) values.push_back(static_cast<unsigned char>(line[i]));
    } else {
      std::string tok;
      while (ss >> tok) {
        if (tok[0] == '(') break;  // "(0x...)" hex echo of the value
        values.push_back(std::stoll(tok));
      }
    }
    out.emplace_back(name, values);
  }
  return out;
}

struct CFrames {
  std::vector<khep_frame> frames;
  static void On(const khep_frame* f, void* ctx) {
    static_cast<CFrames*>(ctx)->frames.push_back(*f);
  }
};

// Re-encode a C-decoded frame with the C codec only: unpack into the
// generated struct, pack again, frame again.
std::vector<uint8_t> CReencode(const khep_frame& f) {
  uint8_t payload[KHEP_MAX_PAYLOAD];
  size_t n = 0;
  switch (f.id) {
#define KHEP_X_C(id_, NAME, name, dir_, len_, seed_)                \
  case id_: {                                                       \
    struct khep_##name m;                                           \
    std::memset(&m, 0, sizeof(m));                                  \
    if (khep_##name##_unpack(&m, f.payload, f.len) != 0) return {}; \
    n = khep_##name##_pack(&m, payload);                            \
    break;                                                          \
  }
    KHEP_MSGS(KHEP_X_C)
#undef KHEP_X_C
    default:
      return {};
  }
  uint8_t out[KHEP_MAX_FRAME];
  int len = khep_frame_encode(out, sizeof(out), f.id, f.seq, payload, static_cast<uint8_t>(n));
  if (len < 0) return {};
  return std::vector<uint8_t>(out, out + len);
}

void test_manifest_covers_every_message(void** state) {
  (void)state;
  std::vector<ManifestEntry> entries = LoadManifest();
  assert_true(entries.size() >= 30);
  std::vector<bool> seen(256, false);
  for (const ManifestEntry& e : entries) {
    if (e.kind == "frame") seen[e.ids.at(0)] = true;
  }
#define KHEP_X_SEEN(id_, NAME, name, dir_, len_, seed_) \
  if (!seen[id_]) fail_msg("no fixture for %s", #NAME);
  KHEP_MSGS(KHEP_X_SEEN)
#undef KHEP_X_SEEN
}

void test_every_fixture_roundtrips(void** state) {
  (void)state;
  unsigned files = 0, frames = 0;
  for (const ManifestEntry& e : LoadManifest()) {
    std::vector<uint8_t> bytes = ReadFile("fixtures/packets/" + e.file);
    assert_true(!bytes.empty() || e.file.empty());

    // The wrapper's stream decoder: frames, ids, counters as listed.
    FrameDecoder dec;
    std::vector<khep_frame> got;
    dec.Feed(bytes.data(), bytes.size(), [&](const khep_frame& f) { got.push_back(f); });
    const khep_parser& c = dec.counters();
    if (got.size() != e.frames || c.rx_ok != e.ok || c.rx_bad_crc != e.bad_crc ||
        c.rx_bad_len != e.bad_len || c.rx_unknown_id != e.unknown_id ||
        c.rx_seq_gaps != e.seq_gaps || c.rx_skipped != e.skipped) {
      fail_msg("%s: frames %zu ok %u crc %u len %u id %u gaps %u skipped %u", e.file.c_str(),
               got.size(), c.rx_ok, c.rx_bad_crc, c.rx_bad_len, c.rx_unknown_id, c.rx_seq_gaps,
               c.rx_skipped);
    }

    // The C parser on the same bytes delivers the same frames.
    khep_parser p;
    khep_parser_init(&p);
    CFrames cf;
    khep_parse_buffer(&p, bytes.data(), bytes.size(), CFrames::On, &cf);
    assert_int_equal(cf.frames.size(), got.size());
    assert_memory_equal(&p, &c, sizeof(p));

    size_t search_from = 0;
    std::vector<uint8_t> concatenated;
    for (size_t i = 0; i < got.size(); i++) {
      const khep_frame& f = got[i];
      assert_int_equal(f.id, e.ids.at(i));
      std::optional<Message> m = Decode(f);
      if (!m) fail_msg("%s: frame %zu does not decode", e.file.c_str(), i);
      assert_int_equal(khep::link::IdOf(*m), f.id);
      khep::link::EncodedFrame enc = Encode(*m, f.seq);
      std::vector<uint8_t> cpp(enc.data(), enc.data() + enc.size);
      std::vector<uint8_t> cc = CReencode(cf.frames[i]);
      if (cpp != cc) fail_msg("%s: C++ and C re-encodings differ", e.file.c_str());
      // The re-encoded frame is in the file, after the previous one.
      auto it = std::search(bytes.begin() + static_cast<long>(search_from), bytes.end(),
                            cpp.begin(), cpp.end());
      if (it == bytes.end())
        fail_msg("%s: frame %zu not re-encoded byte for byte", e.file.c_str(), i);
      search_from = static_cast<size_t>(it - bytes.begin()) + cpp.size();
      concatenated.insert(concatenated.end(), cpp.begin(), cpp.end());
      frames++;
    }
    if (e.kind == "frame") {
      // A one-frame fixture: the whole file, byte for byte.
      if (concatenated != bytes) fail_msg("%s: re-encoding differs from the file", e.file.c_str());
      // And the decoded fields are the ones the .txt documents.
      std::string txt = e.file.substr(0, e.file.size() - 4) + ".txt";
      auto want = TxtFields("fixtures/packets/" + txt);
      auto have = khep::link::Fields(*Decode(got[0]));
      assert_int_equal(want.size(), have.size());
      for (size_t k = 0; k < want.size(); k++) {
        if (want[k].first != have[k].name || want[k].second != have[k].values) {
          fail_msg("%s: field %s differs from %s", e.file.c_str(), have[k].name, txt.c_str());
        }
      }
    }
    files++;
  }
  std::printf("wrapper: %u fixture files, %u frames decoded and re-encoded byte for byte\n", files,
              frames);
  assert_true(files >= 30);
}

// The wire bytes the parser hands on (khep_frame_wire) are the bytes of the
// file, CRC included, and khep_frame_from_wire reads them back.
void test_wire_bytes_are_the_bytes_received(void** state) {
  (void)state;
  unsigned frames = 0;
  for (const ManifestEntry& e : LoadManifest()) {
    std::vector<uint8_t> bytes = ReadFile("fixtures/packets/" + e.file);
    FrameDecoder dec;
    std::vector<khep_frame> got;
    dec.Feed(bytes.data(), bytes.size(), [&](const khep_frame& f) { got.push_back(f); });
    size_t search_from = 0;
    for (const khep_frame& f : got) {
      uint8_t wire[KHEP_MAX_FRAME];
      int n = khep_frame_wire(&f, wire, sizeof(wire));
      assert_int_equal(n, f.len + KHEP_FRAME_OVERHEAD);
      auto it =
          std::search(bytes.begin() + static_cast<long>(search_from), bytes.end(), wire, wire + n);
      if (it == bytes.end()) fail_msg("%s: wire bytes not in the file", e.file.c_str());
      search_from = static_cast<size_t>(it - bytes.begin()) + static_cast<size_t>(n);
      assert_int_equal(khep_frame_wire(&f, wire, static_cast<size_t>(n) - 1), KHEP_ESHORT);

      khep_frame back;
      std::memset(&back, 0, sizeof(back));
      assert_int_equal(khep_frame_from_wire(&back, wire, static_cast<size_t>(n)), 0);
      assert_int_equal(back.id, f.id);
      assert_int_equal(back.seq, f.seq);
      assert_int_equal(back.len, f.len);
      assert_memory_equal(back.payload, f.payload, f.len);
      assert_memory_equal(back.crc, f.crc, 2);
      // One byte short, one too many, or no marker: not one frame.
      assert_int_equal(khep_frame_from_wire(&back, wire, static_cast<size_t>(n) - 1), KHEP_EINVAL);
      wire[n] = 0;
      assert_int_equal(khep_frame_from_wire(&back, wire, static_cast<size_t>(n) + 1), KHEP_EINVAL);
      wire[0] = 0;
      assert_int_equal(khep_frame_from_wire(&back, wire, static_cast<size_t>(n)), KHEP_EINVAL);
      frames++;
    }
  }
  assert_true(frames >= 30);
  // A length byte above the largest payload is refused before any copy.
  uint8_t big[KHEP_MAX_FRAME + 200] = {KHEP_SOF, KHEP_MAX_PAYLOAD + 1};
  khep_frame f;
  assert_int_equal(khep_frame_from_wire(&f, big, KHEP_MAX_PAYLOAD + 1 + KHEP_FRAME_OVERHEAD),
                   KHEP_EINVAL);
}

void test_decode_rejects_wrong_length(void** state) {
  (void)state;
  uint8_t payload[KHEP_MAX_PAYLOAD] = {0};
  assert_false(Decode(KHEP_MSG_TELEMETRY, payload, KHEP_TELEMETRY_LEN - 1).has_value());
  assert_false(Decode(KHEP_MSG_TEXT, payload, KHEP_TEXT_MAX + 1).has_value());
  assert_false(Decode(0x7f, payload, 1).has_value());
  assert_true(Decode(KHEP_MSG_TELEMETRY, payload, KHEP_TELEMETRY_LEN).has_value());
}

void test_typed_roundtrip_and_traits(void** state) {
  (void)state;
  khep_set_speed s{};
  s.left = -127;
  s.right = 99;
  Message m(s);
  assert_int_equal(khep::link::IdOf(m), KHEP_MSG_SET_SPEED);
  assert_string_equal(khep::link::NameOf(m), "SET_SPEED");
  assert_int_equal(khep::link::DirOf(m), KHEP_DIR_H2R);
  khep::link::EncodedFrame f = Encode(m, 200);
  assert_int_equal(f.size, KHEP_SET_SPEED_LEN + KHEP_FRAME_OVERHEAD);
  FrameDecoder dec;
  std::optional<Message> back;
  dec.Feed(f.data(), f.size, [&](const khep_frame& fr) {
    assert_int_equal(fr.seq, 200);
    back = Decode(fr);
  });
  assert_true(back.has_value());
  assert_true(khep::link::SameMessage(m, *back));
  assert_int_equal(std::get<khep_set_speed>(*back).left, -127);
  s.right = 98;
  assert_false(khep::link::SameMessage(m, Message(s)));
  assert_string_equal(khep::link::ToString(m).c_str(), "SET_SPEED left=-127 right=99");
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_manifest_covers_every_message),
      cmocka_unit_test(test_every_fixture_roundtrips),
      cmocka_unit_test(test_wire_bytes_are_the_bytes_received),
      cmocka_unit_test(test_decode_rejects_wrong_length),
      cmocka_unit_test(test_typed_roundtrip_and_traits),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
