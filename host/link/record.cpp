#include "khep/link/record.hpp"

#include <cctype>
#include <cstdlib>
#include <cstring>
#include <type_traits>

namespace khep::link {
namespace {

void PutU32(std::vector<uint8_t>* out, uint32_t v) {
  uint8_t b[4];
  khep_put_u32(b, v);
  out->insert(out->end(), b, b + 4);
}

bool IsDigits(const std::string& s, size_t from, size_t to) {
  if (from >= to || to - from > 11) {
    return false;  // empty, or more digits than an int32 has
  }
  if (s[from] == '-' || s[from] == '+') {
    from++;
  }
  if (from >= to) {
    return false;
  }
  for (size_t i = from; i < to; i++) {
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) {
      return false;
    }
  }
  return true;
}

// Replies whose arguments are integers, with their expected counts
// (khepera2-hardware.md section 4); -1: any count.
int ExpectedValues(char letter) {
  switch (letter) {
    case 'h':
    case 'e':
      return 2;
    case 'n':
    case 'o':
      return 8;
    case 'k':
      return 6;
    case 'i':
    case 'r':
      return 1;
    case 'a':
    case 'c':
    case 'd':
    case 'f':
    case 'g':
    case 'j':
    case 'l':
    case 'p':
    case 'w':
      return 0;
    default:
      return -1;
  }
}

}  // namespace

Record MakeSessionUpRecord(const SessionUp& up) {
  Record r;
  r.kind = RecordKind::kEvent;
  r.data.push_back(static_cast<uint8_t>(EventType::kSessionUp));
  r.data.push_back(static_cast<uint8_t>(up.protocol));
  uint8_t buf[KHEP_MAX_PAYLOAD];
  size_t n = khep_hello_pack(&up.hello, buf);
  r.data.insert(r.data.end(), buf, buf + n);
  n = khep_info_pack(&up.info, buf);
  r.data.insert(r.data.end(), buf, buf + n);
  PutU32(&r.data, up.gap_ms);
  r.data.insert(r.data.end(), up.version.begin(), up.version.end());
  return r;
}

Record MakeSessionDownRecord(const std::string& reason) {
  return MakeTextEvent(EventType::kSessionDown, reason);
}

Record MakeTextEvent(EventType type, const std::string& text) {
  Record r;
  r.kind = RecordKind::kEvent;
  r.data.push_back(static_cast<uint8_t>(type));
  r.data.insert(r.data.end(), text.begin(), text.end());
  return r;
}

Record MakeShutdownRecord(ShutdownPhase phase) {
  Record r;
  r.kind = RecordKind::kEvent;
  r.data.push_back(static_cast<uint8_t>(EventType::kShutdown));
  r.data.push_back(static_cast<uint8_t>(phase));
  return r;
}

std::optional<ShutdownPhase> ShutdownPhaseOf(const Record& r) {
  if (EventTypeOf(r) != EventType::kShutdown || r.data.size() < 2 || r.data[1] > 2) {
    return std::nullopt;
  }
  return static_cast<ShutdownPhase>(r.data[1]);
}

std::optional<EventType> EventTypeOf(const Record& r) {
  if (r.kind != RecordKind::kEvent || r.data.empty()) {
    return std::nullopt;
  }
  uint8_t t = r.data[0];
  if (t < 1 || t > 6) {
    return std::nullopt;
  }
  return static_cast<EventType>(t);
}

std::string EventText(const Record& r) {
  if (r.data.size() <= 1) {
    return {};
  }
  return std::string(r.data.begin() + 1, r.data.end());
}

std::optional<uint32_t> MessageTime(const Message& m) {
  return std::visit(
      [](const auto& v) -> std::optional<uint32_t> {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, ::khep_telemetry> || std::is_same_v<T, ::khep_ambient> ||
                      std::is_same_v<T, ::khep_pong> || std::is_same_v<T, ::khep_fault> ||
                      std::is_same_v<T, ::khep_stats>) {
          return v.t_ms;
        } else {
          return std::nullopt;
        }
      },
      m);
}

Record MakeFrameRecord(RecordKind kind, const ::khep_frame& f) {
  Record r;
  r.kind = kind;
  uint8_t wire[KHEP_MAX_FRAME];
  int n = khep_frame_wire(&f, wire, sizeof(wire));
  if (n > 0) {
    r.data.assign(wire, wire + n);
  }
  return r;
}

std::optional<::khep_frame> FrameOf(const Record& r) {
  if (r.kind != RecordKind::kRxFrame && r.kind != RecordKind::kTxFrame) {
    return std::nullopt;
  }
  ::khep_frame f;
  if (khep_frame_from_wire(&f, r.data.data(), r.data.size()) != 0) {
    return std::nullopt;
  }
  return f;
}

std::optional<StockReply> ParseStockReply(const std::string& raw) {
  // Tolerate stray CRs, NULs and blanks around the reply.
  std::string line;
  for (char c : raw) {
    if (c != '\r' && c != '\0') {
      line.push_back(c);
    }
  }
  size_t b = line.find_first_not_of(" \t");
  size_t e = line.find_last_not_of(" \t");
  if (b == std::string::npos) {
    return std::nullopt;
  }
  line = line.substr(b, e - b + 1);
  // The ROM answers in printable ASCII: anything else is noise on the line
  // (a wrong baud rate, a flood), even where it happens to begin "b,".
  for (char c : line) {
    if ((c < 0x20 || c > 0x7e) && c != '\t') {
      return std::nullopt;
    }
  }
  char letter = line[0];
  if (letter < 'a' || letter > 'z' || (line.size() > 1 && line[1] != ',')) {
    return std::nullopt;
  }
  StockReply reply;
  reply.letter = letter;
  if (line.size() > 2) {
    reply.text = line.substr(2);
  } else if (line.size() == 2) {
    return std::nullopt;  // "x," with nothing after it
  }
  int expected = ExpectedValues(letter);
  if (expected == -1) {
    return reply;  // b, t, ...: free text
  }
  if (line.size() > 1) {
    size_t pos = 2;
    for (;;) {
      size_t comma = line.find(',', pos);
      size_t end = comma == std::string::npos ? line.size() : comma;
      if (!IsDigits(line, pos, end)) {
        return std::nullopt;
      }
      long v = std::strtol(line.c_str() + pos, nullptr, 10);
      reply.values.push_back(static_cast<int32_t>(v));
      if (comma == std::string::npos) {
        break;
      }
      pos = comma + 1;
    }
  }
  if (static_cast<int>(reply.values.size()) != expected) {
    return std::nullopt;
  }
  return reply;
}

LinkEvent RecordAssembler::AssembleReceived(const Message& m) {
  if (std::optional<uint32_t> t = MessageTime(m)) {
    last_robot_t_ms_ = *t;
  }
  return LinkEvent(Received{m, last_robot_t_ms_, false});
}

void RecordAssembler::Reset() {
  last_robot_t_ms_ = 0;
  std::memset(stock_ir_, 0, sizeof(stock_ir_));
}

std::optional<LinkEvent> RecordAssembler::Assemble(const Record& r) {
  switch (r.kind) {
    case RecordKind::kRxFrame: {
      std::optional<::khep_frame> f = FrameOf(r);
      if (!f) {
        return std::nullopt;
      }
      std::optional<Message> m = Decode(*f);
      if (!m) {
        return std::nullopt;
      }
      return AssembleReceived(*m);
    }
    case RecordKind::kRxLine: {
      std::optional<StockReply> reply = ParseStockReply(std::string(r.data.begin(), r.data.end()));
      if (!reply) {
        return std::nullopt;
      }
      if (r.has_robot_t) {
        last_robot_t_ms_ = r.robot_t_ms;
      }
      if (reply->letter == 'n') {
        for (size_t i = 0; i < KHEP_IR_COUNT; i++) {
          int32_t v = reply->values[i];
          stock_ir_[i] = static_cast<uint16_t>(v < 0 ? 0 : v > 1023 ? 1023 : v);
        }
        return std::nullopt;
      }
      if (reply->letter == 'h') {
        ::khep_telemetry t{};
        t.t_ms = last_robot_t_ms_;
        t.left_pulses = reply->values[0];
        t.right_pulses = reply->values[1];
        std::memcpy(t.ir, stock_ir_, sizeof(t.ir));
        return LinkEvent(Received{Message(t), last_robot_t_ms_, true});
      }
      if (reply->letter == 'o') {
        ::khep_ambient a{};
        a.t_ms = last_robot_t_ms_;
        for (size_t i = 0; i < KHEP_IR_COUNT; i++) {
          int32_t v = reply->values[i];
          a.ambient[i] = static_cast<uint16_t>(v < 0 ? 0 : v > 1023 ? 1023 : v);
        }
        return LinkEvent(Received{Message(a), last_robot_t_ms_, true});
      }
      return std::nullopt;
    }
    case RecordKind::kEvent: {
      std::optional<EventType> type = EventTypeOf(r);
      if (type == EventType::kSessionDown) {
        return LinkEvent(SessionDown{EventText(r)});
      }
      if (type == EventType::kSessionUp) {
        const auto& d = r.data;
        const size_t fixed = 2 + KHEP_HELLO_LEN + KHEP_INFO_LEN + 4;
        if (d.size() < fixed || d[1] > 2) {
          return std::nullopt;
        }
        SessionUp up;
        up.protocol = static_cast<Protocol>(d[1]);
        if (khep_hello_unpack(&up.hello, d.data() + 2, KHEP_HELLO_LEN) != 0 ||
            khep_info_unpack(&up.info, d.data() + 2 + KHEP_HELLO_LEN, KHEP_INFO_LEN) != 0) {
          return std::nullopt;
        }
        khep_get_u32(d.data() + 2 + KHEP_HELLO_LEN + KHEP_INFO_LEN, &up.gap_ms);
        up.version.assign(d.begin() + fixed, d.end());
        return LinkEvent(up);
      }
      return std::nullopt;
    }
    default:
      return std::nullopt;
  }
}

}  // namespace khep::link
