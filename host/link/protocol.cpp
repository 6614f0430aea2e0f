#include "khep/link/protocol.hpp"

#include <cstring>
#include <sstream>
#include <type_traits>

namespace khep::link {
namespace {

template <typename T>
std::optional<Message> UnpackAs(const uint8_t* payload, size_t len) {
  T m;
  std::memset(&m, 0, sizeof(m));
  if (MessageTraits<T>::Unpack(&m, payload, len) != 0) {
    return std::nullopt;
  }
  return Message(m);
}

#define KHEP_X_FIELD(t, n) out->push_back({#n, {static_cast<int64_t>(m.n)}});
#define KHEP_X_ARRAY(t, n, c)                                   \
  out->push_back({#n, {}});                                     \
  for (size_t i = 0; i < (c); i++) {                            \
    out->back().values.push_back(static_cast<int64_t>(m.n[i])); \
  }

#define KHEP_X_FIELDS(id_, NAME, name, dir_, len_, seed_)                   \
  void AppendFields(const ::khep_##name& m, std::vector<FieldValue>* out) { \
    KHEP_##NAME##_FIELDS(KHEP_X_FIELD, KHEP_X_ARRAY)(void) m;               \
  }
KHEP_FIXED_MSGS(KHEP_X_FIELDS)
#undef KHEP_X_FIELDS
#undef KHEP_X_FIELD
#undef KHEP_X_ARRAY

void AppendFields(const ::khep_text& m, std::vector<FieldValue>* out) {
  out->push_back({"len", {m.len}});
  out->push_back({"text", {}});
  for (size_t i = 0; i < m.len && i < KHEP_TEXT_MAX; i++) {
    out->back().values.push_back(static_cast<unsigned char>(m.text[i]));
  }
}

}  // namespace

uint8_t IdOf(const Message& m) {
  return std::visit([](const auto& v) { return MessageTraits<std::decay_t<decltype(v)>>::kId; }, m);
}

const char* NameOf(const Message& m) {
  return std::visit([](const auto& v) { return MessageTraits<std::decay_t<decltype(v)>>::kName; },
                    m);
}

int DirOf(const Message& m) {
  return std::visit([](const auto& v) { return MessageTraits<std::decay_t<decltype(v)>>::kDir; },
                    m);
}

std::optional<Message> Decode(uint8_t id, const uint8_t* payload, size_t len) {
  switch (id) {
#define KHEP_X_DECODE(id_, NAME, name, dir_, len_, seed_) \
  case id_:                                               \
    return UnpackAs<::khep_##name>(payload, len);
    KHEP_MSGS(KHEP_X_DECODE)
#undef KHEP_X_DECODE
    default:
      return std::nullopt;
  }
}

size_t PackPayload(const Message& m, uint8_t* buf) {
  return std::visit(
      [buf](const auto& v) { return MessageTraits<std::decay_t<decltype(v)>>::Pack(v, buf); }, m);
}

EncodedFrame Encode(const Message& m, uint8_t seq) {
  uint8_t payload[KHEP_MAX_PAYLOAD];
  size_t len = PackPayload(m, payload);
  EncodedFrame out;
  int n = khep_frame_encode(out.bytes.data(), out.bytes.size(), IdOf(m), seq, payload,
                            static_cast<uint8_t>(len));
  out.size = n > 0 ? static_cast<size_t>(n) : 0;
  return out;
}

bool SameMessage(const Message& a, const Message& b) {
  if (a.index() != b.index()) {
    return false;
  }
  uint8_t pa[KHEP_MAX_PAYLOAD];
  uint8_t pb[KHEP_MAX_PAYLOAD];
  size_t na = PackPayload(a, pa);
  size_t nb = PackPayload(b, pb);
  return na == nb && std::memcmp(pa, pb, na) == 0;
}

std::vector<FieldValue> Fields(const Message& m) {
  std::vector<FieldValue> out;
  std::visit([&out](const auto& v) { AppendFields(v, &out); }, m);
  return out;
}

std::string ToString(const Message& m) {
  std::ostringstream out;
  out << NameOf(m);
  if (const auto* t = std::get_if<::khep_text>(&m)) {
    out << " \"";
    for (size_t i = 0; i < t->len && i < KHEP_TEXT_MAX; i++) {
      unsigned char c = static_cast<unsigned char>(t->text[i]);
      if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
        out << static_cast<char>(c);
      } else {
        static const char kHex[] = "0123456789abcdef";
        out << "\\x" << kHex[c >> 4] << kHex[c & 15];
      }
    }
    out << "\"";
    return out.str();
  }
  for (const FieldValue& f : Fields(m)) {
    out << " " << f.name << "=";
    if (f.values.size() == 1) {
      out << f.values[0];
    } else {
      out << "[";
      for (size_t i = 0; i < f.values.size(); i++) out << (i ? "," : "") << f.values[i];
      out << "]";
    }
  }
  return out.str();
}

}  // namespace khep::link
