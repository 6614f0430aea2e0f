#include "khep/sim/link_faults.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace khep::sim {
namespace {

constexpr int kMinBaud = 300;
constexpr int kMaxBaud = 1000000;

// Stream tags for StreamSeed: one stream per fault and direction.
enum : uint64_t {
  kTagDropToHost = 0x6c696e6b01,
  kTagFlipToHost = 0x6c696e6b02,
  kTagDropToRobot = 0x6c696e6b03,
  kTagFlipToRobot = 0x6c696e6b04,
  kTagGarbage = 0x6c696e6b05,
};

bool ParseNumber(const std::string& s, double* v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(*v);
}

// "3s", "2.5s", "500ms" -> milliseconds; false without a unit or when
// negative.
bool ParseDurationMs(const std::string& s, uint64_t* ms) {
  double scale = 0;
  std::string num;
  if (s.size() > 2 && s.compare(s.size() - 2, 2, "ms") == 0) {
    num = s.substr(0, s.size() - 2);
    scale = 1;
  } else if (s.size() > 1 && s.back() == 's') {
    num = s.substr(0, s.size() - 1);
    scale = 1000;
  } else {
    return false;
  }
  double v;
  if (!ParseNumber(num, &v) || v < 0 || v * scale > 1e12) return false;
  *ms = static_cast<uint64_t>(std::llround(v * scale));
  return true;
}

std::string Got(const std::string& v) { return ", got '" + v + "'"; }

std::string ParseProbability(const std::string& key, const std::string& v, double* p) {
  if (!ParseNumber(v, p) || *p < 0 || *p > 1) {
    return key + ": expected a probability per " + (key == "flip" ? "bit" : "byte") +
           " in [0, 1] (e.g. " + (key == "flip" ? "1e-5" : "0.001") + ")" + Got(v);
  }
  return "";
}

// "Ds@Ts": a window of D from sim time T.
std::string ParseWindow(const std::string& key, const std::string& v, LinkFaultWindow* w) {
  const std::string want =
      key + ": expected DURATION@TIME with units, e.g. " + key + "=3s@60s or 500ms@10s" + Got(v);
  const size_t at = v.find('@');
  if (at == std::string::npos) return want;
  if (!ParseDurationMs(v.substr(0, at), &w->for_ms) ||
      !ParseDurationMs(v.substr(at + 1), &w->at_ms))
    return want;
  if (w->for_ms == 0) return key + ": the duration must be above 0 ms" + Got(v);
  return "";
}

std::string FormatMs(uint64_t ms) {
  if (ms % 1000 == 0) return std::to_string(ms / 1000) + "s";
  return std::to_string(ms) + "ms";
}

std::string FormatNumber(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

}  // namespace

std::string ParseLinkFaults(const std::string& spec, LinkFaultSpec* out) {
  *out = LinkFaultSpec{};
  if (spec.empty()) return "empty (e.g. drop=0.001,flip=1e-5,silent=3s@60s)";
  bool seen_drop = false, seen_flip = false, seen_garbage = false, seen_baud = false;
  std::istringstream fields(spec);
  for (std::string field; std::getline(fields, field, ',');) {
    const size_t eq = field.find('=');
    if (eq == std::string::npos) {
      return "field '" + field +
             "': expected KEY=VALUE (drop, flip, garbage, silent, replug, baud)";
    }
    const std::string key = field.substr(0, eq);
    const std::string v = field.substr(eq + 1);
    auto once = [&](bool* seen) {
      if (*seen) return key + ": given twice";
      *seen = true;
      return std::string();
    };
    std::string e;
    if (key == "drop") {
      if ((e = once(&seen_drop)).empty()) e = ParseProbability(key, v, &out->drop);
    } else if (key == "flip") {
      if ((e = once(&seen_flip)).empty()) e = ParseProbability(key, v, &out->flip);
    } else if (key == "garbage") {
      if ((e = once(&seen_garbage)).empty()) {
        if (v == "flood") {
          out->flood = true;
        } else {
          const size_t slash = v.find('/');
          const std::string n = slash == std::string::npos ? "" : v.substr(0, slash);
          double bytes = 0;
          if (n.size() < 2 || n.back() != 'B' || !ParseNumber(n.substr(0, n.size() - 1), &bytes) ||
              bytes < 1 || bytes > 1e6 || bytes != std::floor(bytes) ||
              !ParseDurationMs(v.substr(slash + 1), &out->garbage_every_ms) ||
              out->garbage_every_ms == 0) {
            e = "garbage: expected BYTES/PERIOD with units (64B/10s: 64 random bytes every 10 s "
                "of sim time; 1 to 1000000 B, a period above 0 ms) or 'flood'" +
                Got(v);
          } else {
            out->garbage_bytes = static_cast<uint32_t>(bytes);
          }
        }
      }
    } else if (key == "silent" || key == "replug") {
      LinkFaultWindow w;
      e = ParseWindow(key, v, &w);
      (key == "silent" ? out->silent : out->replug).push_back(w);
    } else if (key == "baud") {
      if ((e = once(&seen_baud)).empty()) {
        double b = 0;
        if (!ParseNumber(v, &b) || b != std::floor(b) || b < kMinBaud || b > kMaxBaud) {
          e = "baud: expected the robot's UART rate in bit/s, an integer from " +
              std::to_string(kMinBaud) + " to " + std::to_string(kMaxBaud) + Got(v);
        } else {
          out->robot_baud = static_cast<int>(b);
        }
      }
    } else {
      e = "unknown field '" + key + "' (known: drop, flip, garbage, silent, replug, baud)";
    }
    if (!e.empty()) return e;
  }
  if (spec.back() == ',') return "a trailing ',' (an empty field)";
  if (out->flood && (out->drop > 0 || out->flip > 0 || out->robot_baud > 0)) {
    return "garbage=flood replaces the robot's output: drop, flip and baud would change nothing";
  }
  return "";
}

std::string FormatLinkFaults(const LinkFaultSpec& s) {
  std::vector<std::string> f;
  if (s.drop > 0) f.push_back("drop=" + FormatNumber(s.drop));
  if (s.flip > 0) f.push_back("flip=" + FormatNumber(s.flip));
  if (s.flood) f.push_back("garbage=flood");
  if (s.garbage_bytes > 0)
    f.push_back("garbage=" + std::to_string(s.garbage_bytes) + "B/" + FormatMs(s.garbage_every_ms));
  for (const LinkFaultWindow& w : s.silent)
    f.push_back("silent=" + FormatMs(w.for_ms) + "@" + FormatMs(w.at_ms));
  for (const LinkFaultWindow& w : s.replug)
    f.push_back("replug=" + FormatMs(w.for_ms) + "@" + FormatMs(w.at_ms));
  if (s.robot_baud > 0) f.push_back("baud=" + std::to_string(s.robot_baud));
  std::string out;
  for (const std::string& x : f) out += (out.empty() ? "" : ",") + x;
  return out;
}

std::string LinkFaultCounts::ToString() const {
  std::ostringstream o;
  o << "dropped_bytes=" << dropped_bytes << " flipped_bits=" << flipped_bits
    << " garbage_bytes=" << garbage_bytes << " overwritten_bytes=" << overwritten_bytes
    << " silenced_bytes=" << silenced_bytes << " unplugged_bytes=" << unplugged_bytes
    << " framing_errors=" << framing_errors << " replugs=" << replugs;
  return o.str();
}

UartResampler::UartResampler(int tx_baud, int rx_baud)
    : tx_bit_ns_(1e9 / tx_baud),
      rx_bit_ns_(1e9 / rx_baud),
      tx_bits_per_s_(static_cast<uint64_t>(tx_baud)) {}

bool UartResampler::Level(uint64_t bit) const {
  if (bit < base_ || bit >= end_) return true;
  return line_[bit - base_] != 0;
}

void UartResampler::Step(const std::vector<uint8_t>& bytes, std::vector<uint8_t>* out,
                         uint64_t* framing_errors) {
  for (uint8_t b : bytes) {
    pending_.push_back(0);  // start bit
    for (int i = 0; i < 8; ++i) pending_.push_back((b >> i) & 1u);
    pending_.push_back(1);  // two stop bits
    pending_.push_back(1);
  }
  acc_ += tx_bits_per_s_;
  const uint64_t n = acc_ / 1000;
  acc_ -= n * 1000;
  for (uint64_t i = 0; i < n; ++i) {
    if (pending_.empty()) {
      line_.push_back(1);  // idle: mark
    } else {
      line_.push_back(pending_.front());
      pending_.pop_front();
    }
  }
  end_ += n;
  Decode(out, framing_errors);
}

void UartResampler::Decode(std::vector<uint8_t>* out, uint64_t* framing_errors) {
  for (;;) {
    // The start edge: a mark-to-space step at a transmitter bit boundary
    // at or after the receiver began hunting.
    uint64_t k = static_cast<uint64_t>(std::max(0.0, std::ceil(hunt_ns_ / tx_bit_ns_ - 1e-9)));
    // Before its first bit the line idles at mark.
    k = std::max<uint64_t>(k, base_ == 0 ? 0 : base_ + 1);
    while (k < end_ && !((k == 0 || Level(k - 1)) && !Level(k))) ++k;
    if (k >= end_) {
      hunt_ns_ = std::max(hunt_ns_, static_cast<double>(end_) * tx_bit_ns_);
      break;
    }
    const double edge_ns = static_cast<double>(k) * tx_bit_ns_;
    auto sample = [&](int i) {
      return Level(static_cast<uint64_t>((edge_ns + (i + 0.5) * rx_bit_ns_) / tx_bit_ns_));
    };
    const uint64_t last = static_cast<uint64_t>((edge_ns + 9.5 * rx_bit_ns_) / tx_bit_ns_);
    if (last >= end_) {
      hunt_ns_ = edge_ns;  // the frame is not all on the line yet
      break;
    }
    if (sample(0)) {
      hunt_ns_ = edge_ns + 0.5 * rx_bit_ns_;  // a glitch, not a start bit
      continue;
    }
    uint8_t byte = 0;
    for (int i = 0; i < 8; ++i) byte = static_cast<uint8_t>(byte | (sample(1 + i) ? 1u << i : 0u));
    if (!sample(9)) {
      byte = 0;  // framing error: Linux raw mode (no IGNPAR, no PARMRK) reads 0x00
      ++*framing_errors;
    }
    out->push_back(byte);
    hunt_ns_ = edge_ns + 9.5 * rx_bit_ns_;
  }
  // Keep one bit before the hunt point: an edge needs its mark.
  const uint64_t keep = static_cast<uint64_t>(hunt_ns_ / tx_bit_ns_);
  while (base_ + 1 < keep && !line_.empty()) {
    line_.pop_front();
    ++base_;
  }
}

LinkFaults::LinkFaults(const LinkFaultSpec& spec, uint64_t seed, int line_baud)
    : spec_(spec),
      robot_baud_(spec.robot_baud > 0 ? spec.robot_baud : line_baud),
      drop_to_host_(StreamSeed(seed, kTagDropToHost)),
      flip_to_host_(StreamSeed(seed, kTagFlipToHost)),
      drop_to_robot_(StreamSeed(seed, kTagDropToRobot)),
      flip_to_robot_(StreamSeed(seed, kTagFlipToRobot)),
      garbage_(StreamSeed(seed, kTagGarbage)),
      to_host_uart_(robot_baud_, line_baud),
      to_robot_uart_(line_baud, robot_baud_),
      mismatch_(robot_baud_ != line_baud),
      next_burst_ms_(spec.garbage_every_ms) {}

bool LinkFaults::Unplugged(uint64_t t_ms) const {
  return std::any_of(spec_.replug.begin(), spec_.replug.end(),
                     [t_ms](const LinkFaultWindow& w) { return w.Covers(t_ms); });
}

bool LinkFaults::Silent(uint64_t t_ms) const {
  return std::any_of(spec_.silent.begin(), spec_.silent.end(),
                     [t_ms](const LinkFaultWindow& w) { return w.Covers(t_ms); });
}

void LinkFaults::Noise(Rng* drop, Rng* flip, std::vector<uint8_t>* bytes) {
  if (spec_.drop <= 0 && spec_.flip <= 0) return;
  size_t kept = 0;
  for (uint8_t b : *bytes) {
    if (spec_.drop > 0 && drop->Uniform() < spec_.drop) {
      counts_.dropped_bytes++;
      continue;
    }
    if (spec_.flip > 0) {
      for (int i = 0; i < 8; ++i) {
        if (flip->Uniform() < spec_.flip) {
          b = static_cast<uint8_t>(b ^ (1u << i));
          counts_.flipped_bits++;
        }
      }
    }
    (*bytes)[kept++] = b;
  }
  bytes->resize(kept);
}

void LinkFaults::ToHost(uint64_t t_ms, const std::vector<uint8_t>& in, size_t slots,
                        std::vector<uint8_t>* out) {
  scratch_.clear();
  if (mismatch_) {
    to_host_uart_.Step(in, &scratch_, &counts_.framing_errors);
  } else {
    scratch_ = in;
  }
  if (spec_.garbage_every_ms > 0) {
    while (t_ms >= next_burst_ms_) {
      burst_left_ += spec_.garbage_bytes;
      next_burst_ms_ += spec_.garbage_every_ms;
    }
    // A burst takes the line's slots: what the robot sent in them is lost.
    const size_t k = std::min<size_t>(burst_left_, slots);
    if (k > 0) {
      const size_t over = std::min(k, scratch_.size());
      counts_.overwritten_bytes += over;
      std::vector<uint8_t> noise(k);
      FloodBytes(noise.data(), k);
      counts_.garbage_bytes += k;
      scratch_.erase(scratch_.begin(), scratch_.begin() + static_cast<long>(over));
      scratch_.insert(scratch_.begin(), noise.begin(), noise.end());
      burst_left_ -= static_cast<uint32_t>(k);
    }
  }
  Noise(&drop_to_host_, &flip_to_host_, &scratch_);
  if (Silent(t_ms)) {
    counts_.silenced_bytes += scratch_.size();
    return;
  }
  out->insert(out->end(), scratch_.begin(), scratch_.end());
}

void LinkFaults::ToRobot(uint64_t t_ms, const std::vector<uint8_t>& in, std::vector<uint8_t>* out) {
  (void)t_ms;
  std::vector<uint8_t> bytes = in;
  Noise(&drop_to_robot_, &flip_to_robot_, &bytes);
  if (mismatch_) {
    to_robot_uart_.Step(bytes, out, &counts_.framing_errors);
  } else {
    out->insert(out->end(), bytes.begin(), bytes.end());
  }
}

void LinkFaults::FloodBytes(uint8_t* buf, size_t n) {
  for (size_t i = 0; i < n;) {
    uint64_t r = garbage_.NextU64();
    for (int j = 0; j < 8 && i < n; ++j, ++i) {
      buf[i] = static_cast<uint8_t>(r);
      r >>= 8;
    }
  }
}

}  // namespace khep::sim
