// khep-loc-eval: localisation quality of the IR AMCL (khep::localisation)
// in the simulator, in-process (no khepd, no pseudo-terminal): for each seed
// a known-start tracking run, a global-localisation run and a kidnap run
// (loc_trial.hpp), with the figures:
//   known start: position and heading RMSE over the run (and dead reckoning);
//   unknown start: time to converge (target: <= 60 s in >= 9 of 10 seeds);
//   kidnap: time to re-converge (target: <= 60 s in >= 8 of 10 seeds);
// and how often a confident estimate was wrong (> 50 mm or 10 deg off).
//
//   khep-loc-eval [--world PATH] [--seeds N] [--first-seed S] [--minutes M]
//                 [--kinds known,global,kidnap] [--trace DIR] [--quiet]
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "khep/pose.hpp"
#include "khep/sim/world_io.hpp"
#include "loc_trial.hpp"

namespace {

namespace tr = khep::localisation::trial;
using khep::kRadToDeg;

std::string DefaultWorld() {
  std::string src = __FILE__;  // <root>/host/localisation/tools/loc_eval.cpp
  for (int i = 0; i < 4; i++) src.resize(src.find_last_of('/'));
  return src + "/tools/sim/worlds/iar2016.yaml";
}

void Usage(FILE* f) {
  std::fprintf(
      f,
      "usage: khep-loc-eval [options]\n"
      "Localisation quality of khep::localisation in khep::sim (in-process).\n"
      "  --world PATH     world YAML (default tools/sim/worlds/iar2016.yaml)\n"
      "  --seeds N        seeds per kind (default 10)\n"
      "  --first-seed S   first seed (default 1)\n"
      "  --minutes M      simulated minutes per run (default 5)\n"
      "  --kinds LIST     comma list of known, global, kidnap (default all)\n"
      "  --kidnap-at S    kidnap time, seconds (default 60)\n"
      "  --trace DIR      write DIR/<kind>-<seed>.csv per run\n"
      "  --quiet          summary lines only\n"
      "  --set KEY=VALUE  override a LocaliserConfig value (repeatable): n_min, n_max,\n"
      "                   weight_pm, margin_mbit, injection_max_pm, tries, global_tries,\n"
      "                   start_tries, z_hit_pm,\n"
      "                   z_rand_pm, z_miss_pm, z_false_pm, raw_noise_pm, model_sigma_um,\n"
      "                   start_particles, floor (0/1), floor_window (counts), gain (0/1),\n"
      "                   gain_shift, gain_range_um,\n"
      "                   gain_min_signal, player_poses (0/1), dir_bits,\n"
      "                   cone_rays, alpha1_pm .. alpha4_pm, kld_bin_um, injected_mbit, "
      "lost_mbit,\n"
      "                   lost_prior_mbit (0 = no prior, the default), lost_prior_updates,\n"
      "                   lost_local_pm, local_travel_um (0 = no local search),\n"
      "                   local_pm, global_temper_pm (1000 = none), global_travel_um,\n"
      "                   tracking_inject_um (0 = injected poses anywhere),\n"
      "                   calibration (0/1), calibrated_alpha1_pm, distance_fit (0/1)\n");
}

const char* Name(tr::Kind k) {
  return k == tr::Kind::kKnown ? "known" : (k == tr::Kind::kGlobal ? "global" : "kidnap");
}

// --set KEY=VALUE on a LocaliserConfig; false (and *why) for no '=', a
// value that is not a whole number, or an unknown key.
bool Set(khep::localisation::LocaliserConfig* c, const std::string& kv, std::string* why) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos) {
    *why = "expected KEY=VALUE";
    return false;
  }
  const std::string k = kv.substr(0, eq);
  const char* text = kv.c_str() + eq + 1;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno == ERANGE || v < INT32_MIN || v > INT32_MAX) {
    *why = "the value of " + k + " is not a whole number";
    return false;
  }
  *why = "unknown key " + k;
  const int32_t i = static_cast<int32_t>(v);
  if (k == "n_min")
    c->filter.n_min = static_cast<uint32_t>(v);
  else if (k == "n_max")
    c->filter.n_max = static_cast<uint32_t>(v);
  else if (k == "weight_pm")
    c->ir.weight_pm = i;
  else if (k == "margin_mbit")
    c->filter.injection_margin_log2 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "injection_max_pm")
    c->filter.injection_max = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "tries")
    c->injection_tries = i;
  else if (k == "global_tries")
    c->global_injection_tries = i;
  else if (k == "start_tries")
    c->start_injection_tries = i;
  else if (k == "lost_mbit")
    c->filter.lost_log2 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "z_hit_pm")
    c->ir.z_hit_pm = i;
  else if (k == "z_rand_pm")
    c->ir.z_rand_pm = i;
  else if (k == "z_miss_pm")
    c->ir.z_miss_pm = i;
  else if (k == "z_false_pm")
    c->ir.z_false_pm = i;
  else if (k == "raw_noise_pm")
    c->ir.raw_noise_pm = i;
  else if (k == "model_sigma_um")
    c->ir.model_sigma_um = i;
  else if (k == "start_particles")
    c->start_particles = static_cast<uint32_t>(v);
  else if (k == "floor")
    c->ir_floor.enabled = v != 0;
  else if (k == "floor_window")
    c->ir_floor.rise_window_raw = i;
  else if (k == "gain")
    c->ir_gain.enabled = v != 0;
  else if (k == "gain_shift")
    c->ir_gain.shift = i;
  else if (k == "gain_range_um")
    c->ir_gain.max_range_um = i;
  else if (k == "gain_min_signal")
    c->ir_gain.min_signal_raw = i;
  else if (k == "dir_bits")
    c->beam_map.dir_bits = i;
  else if (k == "cone_rays")
    c->beam_map.cone_rays = i;
  else if (k == "alpha1_pm")
    c->motion.alpha1 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "alpha2_pm")
    c->motion.alpha2 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "alpha3_pm")
    c->motion.alpha3 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "alpha4_pm")
    c->motion.alpha4 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "kld_bin_um")
    c->filter.kld_bin_xy_um = i;
  else if (k == "lost_prior_mbit")
    c->filter.lost_prior_cap_log2 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "lost_prior_updates")
    c->filter.lost_prior_updates = static_cast<uint32_t>(v);
  else if (k == "lost_local_pm")
    c->filter.lost_local_share = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "local_travel_um")
    c->filter.local_search_travel_um = i;
  else if (k == "local_pm")
    c->filter.local_injection = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "global_temper_pm")
    c->filter.global_temper = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "tracking_inject_um")
    c->filter.tracking_injection_sd_xy_um = i;
  else if (k == "global_travel_um")
    c->filter.global_min_travel_um = i;
  else if (k == "calibration")
    c->odom_calibration.enabled = v != 0;
  else if (k == "distance_fit")
    c->odom_calibration.fit_distance = v != 0;
  else if (k == "calibrated_alpha1_pm")
    c->calibrated_alpha1 = static_cast<q16_16_t>(v * 65536 / 1000);
  else if (k == "injected_mbit")
    c->filter.injected_log_w = static_cast<q16_16_t>(-v * 65536 / 1000);
  else if (k == "player_poses")
    c->ir.sensors =
        v ? khep::localisation::PlayerIrSensorPoses() : khep::localisation::KheperaIrSensorPoses();
  else
    return false;
  return true;
}

}  // namespace

static int LocEvalMain(int argc, char** argv) {
  std::string world_path = DefaultWorld(), trace_dir, kinds = "known,global,kidnap";
  int seeds = 10;
  uint64_t first = 1;
  double minutes = 5, kidnap_at = 60;
  bool quiet = false;
  khep::localisation::LocaliserConfig base;
  for (int i = 1; i < argc; i++) {
    const std::string a = argv[i];
    auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "khep-loc-eval: %s needs a value\n", what);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      Usage(stdout);
      return 0;
    } else if (a == "--world") {
      world_path = need("--world");
    } else if (a == "--seeds") {
      seeds = std::atoi(need("--seeds"));
    } else if (a == "--first-seed") {
      first = std::strtoull(need("--first-seed"), nullptr, 10);
    } else if (a == "--minutes") {
      minutes = std::atof(need("--minutes"));
    } else if (a == "--kinds") {
      kinds = need("--kinds");
    } else if (a == "--kidnap-at") {
      kidnap_at = std::atof(need("--kidnap-at"));
    } else if (a == "--trace") {
      trace_dir = need("--trace");
    } else if (a == "--set") {
      const std::string kv = need("--set");
      std::string why;
      if (!Set(&base, kv, &why)) {
        std::fprintf(stderr, "khep-loc-eval: --set '%s': %s\n", kv.c_str(), why.c_str());
        return 2;
      }
    } else if (a == "--quiet") {
      quiet = true;
    } else {
      std::fprintf(stderr, "khep-loc-eval: unknown option '%s'\n", a.c_str());
      Usage(stderr);
      return 2;
    }
  }
  if (seeds < 1 || minutes <= 0) {
    std::fprintf(stderr, "khep-loc-eval: --seeds and --minutes must be positive\n");
    return 2;
  }
  khep::sim::World world;
  try {
    world = khep::sim::LoadWorld(world_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "khep-loc-eval: %s\n", e.what());
    return 2;
  }
  std::printf("khep-loc-eval: world %s, seeds %llu..%llu, %.1f min per run\n", world_path.c_str(),
              static_cast<unsigned long long>(first),
              static_cast<unsigned long long>(first + seeds - 1), minutes);
  std::printf(
      "  converged = within 50 mm and 10 deg of the truth for 10 s; confident-wrong = "
      "confident while > 50 mm or 10 deg off\n");
  int failures = 0;
  for (tr::Kind kind : {tr::Kind::kKnown, tr::Kind::kGlobal, tr::Kind::kKidnap}) {
    if (kinds.find(Name(kind)) == std::string::npos) continue;
    std::vector<double> rmse, rmse_th, dr, dr_th, conv;
    int within = 0, conf = 0, conf_wrong = 0, frames = 0;
    double worst_wrong = 0, us = 0;
    for (int s = 0; s < seeds; s++) {
      tr::TrialConfig cfg;
      cfg.loc = base;
      cfg.kind = kind;
      cfg.seed = first + static_cast<uint64_t>(s);
      cfg.duration_s = minutes * 60;
      cfg.kidnap_at_s = kidnap_at;
      FILE* trace = nullptr;
      if (!trace_dir.empty()) {
        const std::string path =
            trace_dir + "/" + Name(kind) + "-" + std::to_string(cfg.seed) + ".csv";
        trace = std::fopen(path.c_str(), "w");
        if (!trace) {
          std::fprintf(stderr, "khep-loc-eval: cannot write %s\n", path.c_str());
          return 1;
        }
        std::fprintf(trace,
                     "t_s,x,y,theta,ex,ey,etheta,confident,particles,cluster_pm,injected,err_mm,"
                     "ir0,ir1,ir2,ir3,ir4,ir5,ir6,ir7,w_slow,w_fast,f0,f1,f2,f3,f4,f5,f6,f7\n");
        cfg.trace = trace;
      }
      const tr::TrialResult r = tr::RunTrial(world, cfg);
      if (trace) std::fclose(trace);
      rmse.push_back(r.rmse_pos_m);
      rmse_th.push_back(r.rmse_theta_rad);
      dr.push_back(r.dr_rmse_pos_m);
      dr_th.push_back(r.dr_rmse_theta_rad);
      conv.push_back(r.converged_s);
      within += r.converged_s >= 0 && r.converged_s <= 60;
      conf += r.confident_frames;
      conf_wrong += r.confident_wrong_frames;
      frames += r.frames;
      worst_wrong = std::fmax(worst_wrong, r.worst_confident_err_m);
      us += r.mean_update_us / seeds;
      if (!quiet) {
        std::printf(
            "  %-6s seed %2llu: %5.1f m driven, %5d updates, RMSE %6.1f mm %5.2f deg, max %6.1f mm",
            Name(kind), static_cast<unsigned long long>(cfg.seed), r.distance_m, r.updates,
            r.rmse_pos_m * 1000, r.rmse_theta_rad * kRadToDeg, r.max_pos_m * 1000);
        if (kind == tr::Kind::kKnown)
          std::printf(", dead reckoning %6.1f mm %5.2f deg", r.dr_rmse_pos_m * 1000,
                      r.dr_rmse_theta_rad * kRadToDeg);
        else
          std::printf(", converged %6.1f s (first confident %6.1f s)", r.converged_s,
                      r.first_confident_s);
        std::printf(
            ", confident %4.1f %% (wrong %d frames, worst %.0f mm), %4.0f us/update, <= %u "
            "particles"
            ", IR gain error %.1f %% (nominal %.1f %%), local searches %u (recovered %u), global "
            "searches %u)\n",
            100.0 * r.confident_frames / r.frames, r.confident_wrong_frames,
            r.worst_confident_err_m * 1000, r.mean_update_us, r.max_particles, 100 * r.gain_rms_err,
            100 * r.gain_rms_err_nominal, r.recovery.local_searches, r.recovery.slides_recovered,
            r.recovery.global_searches);
        std::fflush(stdout);
      }
    }
    auto rms = [](const std::vector<double>& v) {
      double s = 0;
      for (double x : v) s += x * x;
      return std::sqrt(s / v.size());
    };
    std::printf("%s:", Name(kind));
    if (kind == tr::Kind::kKnown) {
      double worst = 0, worst_th = 0;
      for (size_t i = 0; i < rmse.size(); i++) {
        worst = std::fmax(worst, rmse[i]);
        worst_th = std::fmax(worst_th, rmse_th[i]);
      }
      std::printf(
          " position RMSE %.1f mm (worst seed %.1f), heading RMSE %.2f deg (worst seed %.2f);"
          " dead reckoning %.1f mm, %.2f deg",
          rms(rmse) * 1000, worst * 1000, rms(rmse_th) * kRadToDeg, worst_th * kRadToDeg,
          rms(dr) * 1000, rms(dr_th) * kRadToDeg);
      failures += rms(rmse) > 0.020 || rms(rmse_th) * kRadToDeg > 3;
    } else {
      std::printf(" converged within 60 s in %d of %d seeds; times", within, seeds);
      for (double c : conv) std::printf(" %.1f", c);
      failures +=
          within < (kind == tr::Kind::kGlobal ? (9 * seeds + 9) / 10 : (8 * seeds + 9) / 10);
    }
    std::printf(
        "; confident %.1f %% of frames, wrong while confident %d frames (%.2f %%, worst %.0f mm);"
        " %.0f us/update\n",
        100.0 * conf / frames, conf_wrong, 100.0 * conf_wrong / frames, worst_wrong * 1000, us);
    std::fflush(stdout);
  }
  return failures == 0 ? 0 : 1;
}

// No exception leaves main: what failed is named, with the documented exit
// code (2 bad input, 1 run-time failure).
int main(int argc, char** argv) {
  try {
    return LocEvalMain(argc, argv);
  } catch (const khep::world::WorldError& e) {
    std::fprintf(stderr, "khep-loc-eval: %s\n", e.what());
    return 2;
  } catch (const khep::mapping::MapError& e) {
    std::fprintf(stderr, "khep-loc-eval: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "khep-loc-eval: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "khep-loc-eval: failed: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "khep-loc-eval: failed: an unknown exception\n");
    return 1;
  }
}
