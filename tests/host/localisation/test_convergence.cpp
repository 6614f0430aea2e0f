// host/localisation end to end in the simulator: khep::sim's robot (physics,
// wheel slip and odometry error, IR cones with per-sensor gain and floor,
// all from the hardware sheet) drives the iar2016 arena under the trial
// harness's wall-following driver (tools/eval/loc/loc_trial.hpp),
// and the Localiser, fed the host odometry and the raw IR readings every
// 20 ms, must track it from a known start, find it from an unknown start
// and recover after a kidnap. Short runs with fixed seeds: deterministic,
// a few seconds each. khep-loc-eval measures the same over 10 seeds and
// 5 minutes.
#include <cmath>
#include <cstdint>
#include <initializer_list>

#include "khep/sim/world_io.hpp"
#include "loc_trial.hpp"

#include "cmocka_cpp.hpp"

namespace {

namespace tr = khep::localisation::trial;
constexpr double kDeg = 3.14159265358979323846 / 180;

const khep::sim::World& Iar2016() {
  static const khep::sim::World w = khep::sim::LoadWorld("../tools/sim/worlds/iar2016.yaml");
  return w;
}

void Print(const char* what, const tr::TrialResult& r) {
  print_message(
      "%s: %.1f m driven, %d updates, RMSE %.1f mm %.2f deg, max %.1f mm, converged %.1f s, "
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

// Global start and kidnap: the filter's random path changes with any change
// to it, and one seed's run can fall either side of a threshold by chance
// (khep-loc-eval over 30 seeds: 28 of 30 kidnaps recovered within 60 s), so
// each case runs three seeds and needs two of them. `good` judges a run.
template <class Good>
int SeedsGood(const char* what, tr::TrialConfig c, std::initializer_list<uint64_t> seeds,
              Good good) {
  int n = 0;
  for (uint64_t seed : seeds) {
    c.seed = seed;
    const tr::TrialResult r = tr::RunTrial(Iar2016(), c);
    Print(what, r);
    if (good(r)) n++;
  }
  print_message("%s: %d of %zu seeds good\n", what, n, seeds.size());
  return n;
}

void test_global_localisation_converges(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kGlobal;
  c.duration_s = 60;
  // Found within 45 s, and never confident while more than 50 mm or
  // 10 deg off (at most 1 % of the frames). Not the RMSE from convergence
  // on: a search that has found the robot may go on for a while (the
  // cloud is at n_max and keeps injecting until one resampling leaves it
  // tight), and its estimate then jumps to other clusters now and again
  // while it says it is not confident, which the mission does not trust.
  const int good = SeedsGood("global start", c, {5, 6, 7}, [](const tr::TrialResult& r) {
    return r.converged_s >= 0 && r.converged_s <= 45 && r.confident_wrong_frames * 100 <= r.frames;
  });
  assert_true(good >= 2);
}

void test_recovers_from_a_kidnap(void** state) {
  (void)state;
  tr::TrialConfig c;
  c.kind = tr::Kind::kKidnap;
  c.kidnap_at_s = 60;
  c.duration_s = 125;
  // The criterion: recovered within 60 s of the kidnap.
  const int good = SeedsGood("kidnap", c, {10, 11, 12}, [](const tr::TrialResult& r) {
    return r.converged_s >= 0 && r.converged_s <= 60 && r.rmse_pos_m < 0.030;
  });
  assert_true(good >= 2);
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
