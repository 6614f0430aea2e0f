// The reactive IR wander: drive straight, steer away from what the side
// sensors see, spin in place when the front is blocked. A Braitenberg-style
// vehicle on the proximity sensors (0 left side .. 5 right side, hardware
// sheet section 1) with one bit of memory: a spin, once begun, keeps its
// direction until the front is clear, so a corner does not make it dither
// between left and right.
//
// Proximity readings in, wheel speeds out, no time: the caller decides how
// often to send the command. Deterministic.
#pragma once

#include <cstdint>

namespace khep::control {

struct WanderParams {
  int threshold_raw = 300;  // a reading above this is "near"
  int cruise = 20;          // wheel speed straight ahead, pulses per 10 ms
  int turn = 12;            // added / subtracted to steer, and the spin speed
};

// Wheel speeds in pulses per 10 ms, not yet clamped to the wire's range.
struct WanderCommand {
  int left = 0;
  int right = 0;
};

class Wander {
 public:
  explicit Wander(const WanderParams& params = {}) : p_(params) {}

  // One step on the kIrCount proximity readings (0..1023, larger = nearer;
  // only sensors 0..5 are used).
  WanderCommand Step(const uint16_t* ir);

  // -1 spinning left, +1 spinning right, 0 not spinning.
  int spin() const { return spin_; }
  const WanderParams& params() const { return p_; }

 private:
  WanderParams p_;
  int spin_ = 0;
};

}  // namespace khep::control
