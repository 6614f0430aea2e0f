// Faults on the simulated robot's serial link (khep-sim --link-faults SPEC),
// applied to the bytes between the robot's UART and the pseudo-terminal, so
// khepd meets them on the real pty exactly as from a bad cable. Every
// random choice comes from streams derived from the run's seed, so a
// lockstep run with faults is as reproducible as one without.
//
// SPEC is a comma-separated list of fields (tools/sim/README.md, "Link
// faults", says what each models and what it does not):
//   drop=P          each byte, either way, is lost with probability P
//   flip=P          each bit, either way, is inverted with probability P
//   garbage=NB/Ts   every T (s or ms) of sim time N random bytes take the
//                   line towards the host, in place of what the robot sent
//   garbage=flood   the robot says nothing but random bytes, as fast as the
//                   pty takes them (no line rate: a pty has none)
//   silent=Ds@Ts    from sim time T, for D, no byte reaches the host (the
//                   robot still hears it); repeatable
//   replug=Ds@Ts    at T the pty is closed (the host's reads fail, its link
//                   path vanishes), after D a new one appears at the same
//                   --link path; repeatable
//   baud=R          the robot's UART runs at R bit/s while the host's runs
//                   at --baud: each side samples the other's waveform at its
//                   own rate (start-bit hunt, mid-bit samples, a stop bit
//                   sampled low delivers 0x00, as Linux does in raw mode)
// Probabilities are numbers in [0, 1]; times need their unit (3s, 500ms).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "khep/sim/rng.hpp"

namespace khep::sim {

struct LinkFaultWindow {
  uint64_t at_ms = 0;   // sim time it begins
  uint64_t for_ms = 0;  // how long it lasts
  bool Covers(uint64_t t_ms) const { return t_ms >= at_ms && t_ms - at_ms < for_ms; }
};

struct LinkFaultSpec {
  double drop = 0;             // per byte, both directions
  double flip = 0;             // per bit, both directions
  uint32_t garbage_bytes = 0;  // per burst, towards the host
  uint64_t garbage_every_ms = 0;
  bool flood = false;  // garbage=flood
  std::vector<LinkFaultWindow> silent;
  std::vector<LinkFaultWindow> replug;
  int robot_baud = 0;  // 0: the line's own rate

  bool any() const {
    return drop > 0 || flip > 0 || garbage_bytes > 0 || flood || !silent.empty() ||
           !replug.empty() || robot_baud > 0;
  }
};

// Parses SPEC. Returns "" on success, else a message naming the field, what
// it expects (with its unit) and what it got; *out is then unspecified.
std::string ParseLinkFaults(const std::string& spec, LinkFaultSpec* out);

// The spec in its own grammar, for the log ("drop=0.001,silent=3s@60s").
std::string FormatLinkFaults(const LinkFaultSpec& s);

// What the faults did, for the log and events.log.
struct LinkFaultCounts {
  uint64_t dropped_bytes = 0;      // lost to drop=, both directions
  uint64_t flipped_bits = 0;       // inverted by flip=, both directions
  uint64_t garbage_bytes = 0;      // random bytes sent in bursts or the flood
  uint64_t overwritten_bytes = 0;  // the robot's bytes a burst took the place of
  uint64_t silenced_bytes = 0;     // the robot's bytes lost while silent
  uint64_t unplugged_bytes = 0;    // bytes lost either way while unplugged
  uint64_t framing_errors = 0;     // baud=: frames whose stop bit was low
  uint64_t replugs = 0;            // pty reopened
  std::string ToString() const;    // "dropped_bytes=... ..."
};

// One UART receiver sampling the waveform of a transmitter at another rate.
// Both run from the same sim clock; Step() is called once per ms.
class UartResampler {
 public:
  UartResampler(int tx_baud, int rx_baud);
  // The transmitter sends `bytes` (8N2) this ms, then idles for the rest
  // of its bit slots; appends what the receiver decodes to *out.
  void Step(const std::vector<uint8_t>& bytes, std::vector<uint8_t>* out, uint64_t* framing_errors);

 private:
  bool Level(uint64_t bit) const;  // true: mark (1)
  void Decode(std::vector<uint8_t>* out, uint64_t* framing_errors);

  double tx_bit_ns_;
  double rx_bit_ns_;
  uint64_t tx_bits_per_s_;
  uint64_t acc_ = 0;             // bit-slot accumulator (bits * 1000)
  std::deque<uint8_t> pending_;  // bits queued, not yet on the line
  std::deque<uint8_t> line_;     // levels on the line from bit base_
  uint64_t base_ = 0;            // index of line_[0]
  uint64_t end_ = 0;             // bits on the line so far
  double hunt_ns_ = 0;           // receiver looks for a start edge from here
};

// The faults of one run, both directions.
class LinkFaults {
 public:
  // line_baud is the pty's (the host's UART's) rate.
  LinkFaults(const LinkFaultSpec& spec, uint64_t seed, int line_baud);

  const LinkFaultSpec& spec() const { return spec_; }
  // The robot's UART rate: robot_baud, else line_baud.
  int robot_baud() const { return robot_baud_; }
  bool flood() const { return spec_.flood; }

  // True while a replug window holds the pty closed at t_ms.
  bool Unplugged(uint64_t t_ms) const;
  bool Silent(uint64_t t_ms) const;

  // Robot to host: the robot's UART sent `in` this ms; `slots` is how many
  // bytes the host's line carries in one ms. Appends what the host's UART
  // delivers to *out.
  void ToHost(uint64_t t_ms, const std::vector<uint8_t>& in, size_t slots,
              std::vector<uint8_t>* out);
  // Host to robot: the host's UART sent `in` this ms; appends what the
  // robot's UART delivers to *out.
  void ToRobot(uint64_t t_ms, const std::vector<uint8_t>& in, std::vector<uint8_t>* out);
  // Random bytes for the flood.
  void FloodBytes(uint8_t* buf, size_t n);

  void CountReplug() { counts_.replugs++; }
  void CountFlood(uint64_t n) { counts_.garbage_bytes += n; }
  void CountOverwritten(uint64_t n) { counts_.overwritten_bytes += n; }
  void CountUnplugged(uint64_t n) { counts_.unplugged_bytes += n; }
  const LinkFaultCounts& counts() const { return counts_; }

 private:
  void Noise(Rng* drop, Rng* flip, std::vector<uint8_t>* bytes);

  LinkFaultSpec spec_;
  int robot_baud_;
  Rng drop_to_host_, flip_to_host_, drop_to_robot_, flip_to_robot_, garbage_;
  UartResampler to_host_uart_, to_robot_uart_;
  bool mismatch_;
  uint64_t next_burst_ms_ = 0;
  uint32_t burst_left_ = 0;
  std::vector<uint8_t> scratch_;
  LinkFaultCounts counts_;
};

}  // namespace khep::sim
