// host/localisation end to end in the simulator: khep::sim's robot (physics,
// wheel slip and odometry error, IR cones with per-sensor gain and floor,
// all from the hardware sheet) drives the iar2016 arena under the trial
// harness's wall-following driver (host/localisation/tools/loc_trial.hpp),
// and the Localiser, fed the host odometry and the raw IR readings every
// 20 ms, must track it from a known start, find it from an unknown start
// and recover after a kidnap. Short runs with fixed seeds: deterministic,
// a few seconds each. khep-loc-eval measures the same over 10 seeds and
// 5 minutes.
#include <cmath>

#include "cmocka_cpp.hpp"
#include "khep/sim/world_io.hpp"
#include "loc_trial.hpp"

namespace {

namespace tr = khep::localisation::trial;
constexpr double kDeg = 3.14159265358979323846 / 180;

const khep::sim::World& Iar2016() {
  static const khep::sim::World w = khep::sim::LoadWorld("../tools/sim/worlds/iar2016.yaml");
  return w;
}

void Print(const char* what, const tr::TrialResult& r) {
  print_message("%s: %.1f m driven, %d updates, RMSE %.1f mm %.2f deg, max %.1f mm, converged %.1f s, "
                "confident %.1f %% (wrong %d frames), dead reckoning %.1f mm\n",
                what, r.distance_m, r.updates, r.rmse_pos_m * 1000, r.rmse_theta_rad / kDeg,
                r.max_pos_m * 1000, r.converged_s, 100.0 * r.confident_frames / r.frames,
                r.confident_wrong_frames, r.dr_rmse_pos_m * 1000);
}

void test_tracks_from_a_known_start(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kKnown;
  c.seed = 1;
  c.duration_s = 60;
  const tr::TrialResult r = tr::RunTrial(Iar2016(), c);
  Print("known start", r);
  assert_true(r.distance_m > 2);
  assert_true(r.rmse_pos_m < 0.020);
  assert_true(r.rmse_theta_rad < 5 * kDeg);
  assert_true(r.max_pos_m < 0.060);
  assert_true(r.dr_rmse_pos_m > 2 * r.rmse_pos_m);  // better than the odometry alone
}

// The per-sensor gain estimates (IrGainParams) end nearer the simulator's
// drawn gains than the nominal gain they start from.
void test_learns_the_ir_gains(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kKnown;
  c.seed = 3;
  c.duration_s = 300;
  const tr::TrialResult r = tr::RunTrial(Iar2016(), c);
  print_message("IR gain error %.1f %% (nominal %.1f %%)\n", 100 * r.gain_rms_err,
                100 * r.gain_rms_err_nominal);
  assert_true(r.gain_rms_err < r.gain_rms_err_nominal);
}

void test_global_localisation_converges(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kGlobal;
  c.seed = 5;
  c.duration_s = 60;
  const tr::TrialResult r = tr::RunTrial(Iar2016(), c);
  Print("global start", r);
  assert_true(r.converged_s >= 0 && r.converged_s <= 45);
  assert_true(r.rmse_pos_m < 0.020);  // from convergence on
}

void test_recovers_from_a_kidnap(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kKidnap;
  c.seed = 10;
  c.kidnap_at_s = 60;
  // The criterion: recovered within 60 s of the kidnap (this seed
  // takes 54 s since per-sensor gain tracking; 18 s before it).
  c.duration_s = 125;
  const tr::TrialResult r = tr::RunTrial(Iar2016(), c);
  Print("kidnap", r);
  assert_true(r.converged_s >= 0 && r.converged_s <= 60);
  assert_true(r.rmse_pos_m < 0.030);  // from re-convergence on
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_tracks_from_a_known_start),
      cmocka_unit_test(test_learns_the_ir_gains),
      cmocka_unit_test(test_global_localisation_converges),
      cmocka_unit_test(test_recovers_from_a_kidnap),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
