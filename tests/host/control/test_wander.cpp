// The reactive wander: straight on a clear path, steering away from the
// nearer side, a spin when the front is blocked that keeps its direction
// until the front is clear (below half the threshold).
#include <cstdint>

#include "khep/control/wander.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::control::Wander;
using khep::control::WanderCommand;
using khep::control::WanderParams;

struct Ir {
  uint16_t v[8] = {};
};

Ir With(int k, uint16_t value, Ir ir = {}) {
  ir.v[k] = value;
  return ir;
}

void test_cruise_when_clear(void** state) {
  (void)state;
  Wander w;
  const WanderCommand c = w.Step(Ir{}.v);
  assert_int_equal(c.left, 20);
  assert_int_equal(c.right, 20);
  assert_int_equal(w.spin(), 0);
}

void test_steers_away_from_a_side(void** state) {
  (void)state;
  Wander w;
  WanderCommand c = w.Step(With(0, 400).v);  // left side near: turn right
  assert_int_equal(c.left, 32);
  assert_int_equal(c.right, 8);
  c = w.Step(With(5, 400).v);  // right side near: turn left
  assert_int_equal(c.left, 8);
  assert_int_equal(c.right, 32);
  c = w.Step(With(4, 300).v);  // at the threshold is not near
  assert_int_equal(c.left, 20);
  assert_int_equal(c.right, 20);
}

void test_spin_keeps_its_direction(void** state) {
  (void)state;
  WanderParams p;
  p.turn = 10;
  Wander w(p);
  // Front blocked, the left side nearer: spin right (clockwise).
  WanderCommand c = w.Step(With(2, 500, With(1, 200)).v);
  assert_int_equal(w.spin(), 1);
  assert_int_equal(c.left, 10);
  assert_int_equal(c.right, -10);
  // Now the right side is nearer, but the spin goes on while any front
  // sensor reads above half the threshold.
  c = w.Step(With(4, 200).v);
  assert_int_equal(w.spin(), 1);
  assert_int_equal(c.left, 10);
  // Clear: cruise again.
  c = w.Step(With(4, 150).v);
  assert_int_equal(w.spin(), 0);
  assert_int_equal(c.left, 20);
  assert_int_equal(c.right, 20);
  // Blocked with the right side nearer: spin left.
  c = w.Step(With(3, 500, With(5, 900)).v);
  assert_int_equal(w.spin(), -1);
  assert_int_equal(c.left, -10);
  assert_int_equal(c.right, 10);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_cruise_when_clear),
      cmocka_unit_test(test_steers_away_from_a_side),
      cmocka_unit_test(test_spin_keeps_its_direction),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
