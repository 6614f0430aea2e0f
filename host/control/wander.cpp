#include "khep/control/wander.hpp"

#include <algorithm>

namespace khep::control {

WanderCommand Wander::Step(const uint16_t* ir) {
  const int thr = p_.threshold_raw;
  const int l = std::max({ir[0], ir[1], ir[2]});
  const int r = std::max({ir[3], ir[4], ir[5]});
  const int front = std::max(ir[2], ir[3]);
  WanderCommand c;
  // Hysteresis: a spin goes on until the four front sensors read at most
  // half the threshold, so a corner does not start and stop it each step.
  if (front > thr || (spin_ != 0 && std::max({ir[1], ir[2], ir[3], ir[4]}) > thr / 2)) {
    if (spin_ == 0) spin_ = l >= r ? 1 : -1;
    c.left = spin_ * p_.turn;
    c.right = -spin_ * p_.turn;
    return c;
  }
  spin_ = 0;
  c.left = c.right = p_.cruise;
  if (l > thr && l >= r) {
    c.left += p_.turn;
    c.right -= p_.turn;
  } else if (r > thr) {
    c.left -= p_.turn;
    c.right += p_.turn;
  }
  return c;
}

}  // namespace khep::control
