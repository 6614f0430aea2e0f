#include "khep/task/mission.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "khep/task/round_order.hpp"
#include "khep/planning/tour.hpp"

namespace khep::task {

using control::Twist;

const char* ToString(State s) {
  switch (s) {
    case State::kIdle: return "idle";
    case State::kExploreFirst: return "explore_first";
    case State::kHoming: return "homing";
    case State::kPickUp: return "pick_up";
    case State::kExplore: return "explore";
    case State::kGoToFood: return "go_to_food";
    case State::kReturnToNest: return "return_to_nest";
    case State::kDropOff: return "drop_off";
    case State::kRelocalise: return "relocalise";
    case State::kUnstuck: return "unstuck";
  }
  return "?";
}

const char* ToString(ReplanReason r) {
  switch (r) {
    case ReplanReason::kNewLeg: return "new_leg";
    case ReplanReason::kFoodCollected: return "food_collected";
    case ReplanReason::kDropOff: return "drop_off";
    case ReplanReason::kOffPath: return "off_path";
    case ReplanReason::kLowConfidence: return "low_confidence";
    case ReplanReason::kUnstuck: return "unstuck";
    case ReplanReason::kMapChanged: return "map_changed";
  }
  return "?";
}

namespace {

constexpr uint32_t kNominalStepMs = 20;  // KHEP_TELEMETRY_PERIOD_MS
constexpr uint32_t kRetryMs = 1000;      // pause between failed planning attempts
constexpr uint32_t kLightLostMs = 2000;  // homing gives up when the light is gone this long

double Dist(Point2 a, Point2 b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }
Point2 Pos(const Pose2& p) { return {p.x_m, p.y_m}; }
// a is at or after b on the wrapping robot clock.
bool NotBefore(uint32_t a, uint32_t b) { return static_cast<int32_t>(a - b) >= 0; }

}  // namespace

Mission::Mission(const MissionConfig& config, const mapping::MapImage& map)
    : config_(config),
      planner_(config.route),
      follower_(config.follower),
      limiter_(config.limits),
      baseline_(config.ir_baseline),
      avoidance_(config.avoidance),
      stall_(config.stall),
      unstuck_(config.unstuck, config.drive),
      wall_(config.wall_follow, config.drive),
      ambient_(config.food_sensing) {
  SetMap(map);
  map_changed_ = false;
  state_ = planner_.has_map() ? State::kExploreFirst : State::kIdle;
}

planning::OccupancyView Mission::View() const { return planning::ViewOf(map_); }

void Mission::SetMap(const mapping::MapImage& map) {
  map_ = map;
  planner_.SetMap(View());
  control::CoverageGrid fresh = control::CoverageGrid::Like(View());
  if (coverage_.width() > 0) fresh.CopySeenFrom(coverage_);
  coverage_ = std::move(fresh);
  map_changed_ = true;
  if (state_ == State::kIdle && planner_.has_map()) state_ = State::kExploreFirst;
}

bool Mission::Driving() const {
  return state_ == State::kExploreFirst || state_ == State::kHoming ||
         state_ == State::kExplore || state_ == State::kGoToFood ||
         state_ == State::kReturnToNest;
}

void Mission::Enter(State s) {
  state_ = s;
  state_ms_ = now_ms_;
  stall_.Reset();
}

void Mission::CountReplan(ReplanReason why) {
  ++counters_.replans;
  switch (why) {
    case ReplanReason::kFoodCollected: ++counters_.replans_food_collected; break;
    case ReplanReason::kDropOff: ++counters_.replans_drop_off; break;
    case ReplanReason::kOffPath: ++counters_.replans_off_path; break;
    case ReplanReason::kLowConfidence: ++counters_.replans_low_confidence; break;
    case ReplanReason::kUnstuck: ++counters_.replans_unstuck; break;
    default: break;
  }
  out_.replanned = why;
}

bool Mission::Ignored(Point2 p) const {
  for (const IgnoreZone& z : ignore_) {
    if (!NotBefore(now_ms_, z.until_ms) && Dist(z.at, p) < config_.known_light_radius_m) {
      return true;
    }
  }
  return false;
}

bool Mission::NewLamp() const {
  const Point2 here = Pos(pose_);
  if (Ignored(here)) return false;
  // Near a known site its own light explains what the sensors see.
  for (const FoodSite& s : sites_.all()) {
    if (Dist(s.position, here) < config_.known_light_radius_m) return false;
  }
  const auto lamp = ambient_.lamp_estimate();
  return !lamp || (sites_.Near(*lamp, config_.merge_radius_m) == nullptr && !Ignored(*lamp));
}

void Mission::MarkCoverage() {
  // Marking coverage from a wrong pose would hide the very space not seen.
  if (config_.coverage_needs_confidence && !in_.estimate.confident) return;
  const Point2 p = Pos(pose_);
  if (covered_once_ && Dist(p, last_cover_at_) < 0.01) return;
  const planning::OccupancyView view = View();
  coverage_.MarkDisc(p, config_.explore.sense_radius_m, &view, config_.explore.frontier.classes);
  last_cover_at_ = p;
  covered_once_ = true;
}

Outputs Mission::Step(const Inputs& in) {
  const uint32_t dt = started_ ? control::ElapsedMs(in.t_ms, now_ms_) : kNominalStepMs;
  now_ms_ = in.t_ms;
  in_ = in;
  pose_ = in.estimate.pose;
  out_ = Outputs{};
  if (!started_) {
    started_ = true;
    state_ms_ = now_ms_;
    confident_ = in.estimate.confident;
    confidence_since_ms_ = now_ms_;
    retry_ms_ = now_ms_;
  }
  if (in.estimate.confident != confident_) {
    confident_ = in.estimate.confident;
    confidence_since_ms_ = now_ms_;
  }
  {
    const auto& c = in.estimate.covariance;
    const double var_xy = c[0] + c[4];
    const bool known = var_xy > 0 || c[8] > 0;
    tight_ = known && var_xy <= config_.tight_sd_xy_m * config_.tight_sd_xy_m;
    if (confident_) {
      was_confident_ = true;
      last_confident_ms_ = now_ms_;
    }
    // A jump: the estimate moved farther than the wheels did.
    if (have_last_) {
      const double wheels_m =
          0.5 *
          (std::abs(control::PulseDelta(in.left_pulses, last_left_)) +
           std::abs(control::PulseDelta(in.right_pulses, last_right_))) *
          config_.drive.mm_per_pulse * 1e-3;
      if (Dist(Pos(pose_), Pos(last_pose_)) > wheels_m + config_.jump_m) {
        jumped_ = true;
        last_jump_ms_ = now_ms_;
      }
    }
    have_last_ = true;
    last_pose_ = pose_;
    last_left_ = in.left_pulses;
    last_right_ = in.right_pulses;
    const bool settled = !jumped_ || Elapsed(last_jump_ms_) >= config_.dropoff_settled_ms;
    const bool recent = was_confident_ && Elapsed(last_confident_ms_) <= config_.dropoff_recent_ms;
    dropoff_sure_ = settled && (confident_ || (recent && known && var_xy <= config_.dropoff_sd_xy_m *
                                                                            config_.dropoff_sd_xy_m));
  }
  // Sensing first, so every decision below sees this sample.
  baseline_.Update(in.ir, dt);
  if (control::WallFollower::SeesWall(baseline_.Signals(in.ir), config_.wall_follow.seen_signal)) {
    wall_seen_ = true;
    wall_seen_ms_ = now_ms_;
  } else if (wall_seen_ && Elapsed(wall_seen_ms_) >= config_.wall_seen_hold_ms) {
    wall_seen_ = false;
  }
  const control::StuckReason stuck =
      stall_.Update(now_ms_, limiter_.last(), in.left_pulses, in.right_pulses, in.ir);
  if (in.has_ambient) ambient_.Update(in.ambient, pose_);
  MarkCoverage();
  ignore_.erase(std::remove_if(ignore_.begin(), ignore_.end(),
                               [this](const IgnoreZone& z) { return NotBefore(now_ms_, z.until_ms); }),
                ignore_.end());

  if (in.key_press) {
    ++counters_.key_presses;
    if (Driving()) {
      const FoodSite* s = sites_.Near(Pos(pose_), config_.merge_radius_m);
      StartPause(State::kPickUp, s ? s->id : 0, true);
    }
  }
  // A new map invalidates the route, not the goal.
  if (map_changed_ && Driving()) {
    map_changed_ = false;
    if (leg_.kind != LegKind::kNone) Replan(ReplanReason::kMapChanged);
  }

  bool use_avoidance = false;
  Twist want = Decide(in, stuck, &use_avoidance);
  if (use_avoidance) {
    const control::AvoidanceOutput a =
        avoidance_.Apply(baseline_.Signals(in.ir), want, now_ms_);
    want = a.twist;
    out_.avoiding = a.active;
    recently_avoiding_ = a.recently_active;
    counters_.avoidance_steps += a.active;
  } else {
    recently_avoiding_ = false;
  }
  out_.wheels = limiter_.Limit(control::CommandFromTwist(want, config_.drive), dt);

  counters_.food_known = static_cast<int>(sites_.all().size());
  counters_.food_carried = sites_.carried();
  out_.state = state_;
  out_.state_name = ToString(state_);
  if (leg_.kind != LegKind::kNone && state_ != State::kHoming) out_.goal = leg_.goal;
  out_.path_version = path_version_;
  out_.counters = counters_;
  return out_;
}

Twist Mission::Decide(const Inputs& in, control::StuckReason stuck, bool* use_avoidance) {
  (void)in;
  switch (state_) {
    case State::kIdle:
      return {};
    case State::kPickUp:
      if (Elapsed(state_ms_) >= config_.pickup_ms) FinishPickUp();
      return {};
    case State::kDropOff:
      if (Elapsed(state_ms_) >= config_.dropoff_ms) FinishDropOff();
      return {};
    case State::kUnstuck:
      return UnstuckStep();
    case State::kRelocalise:
      if (stuck != control::StuckReason::kNone) {
        StartUnstuck();
        return {};
      }
      *use_avoidance = true;
      return RelocaliseStep();
    default:
      break;
  }

  // Driving states: safety first, then localisation, then food.
  if (stuck != control::StuckReason::kNone) {
    StartUnstuck();
    return {};
  }
  const uint32_t patience_ms = tight_       ? config_.low_confidence_tight_ms
                               : wall_seen_ ? config_.low_confidence_wall_ms
                                            : config_.low_confidence_ms;
  if (!confident_ && Elapsed(confidence_since_ms_) >= patience_ms) {
    StartRelocalise();
    return {};
  }
  *use_avoidance = true;
  if (state_ != State::kHoming && ambient_.light_near()) {
    // Passing over a known uncollected site: take it. A light that comes
    // from no known site is a new lamp: home on it. Known sites are visited
    // in tour order, not homed on from afar.
    const FoodSite* under = sites_.Near(Pos(pose_), config_.merge_radius_m);
    if (ambient_.at_food() && under != nullptr && !under->carried) {
      StartPause(State::kPickUp, under->id, false);
      return {};
    }
    if (under == nullptr && NewLamp()) {
      if (ambient_.at_food()) {
        StartPause(State::kPickUp, 0, false);
        return {};
      }
      StartHoming(0);
    }
  }

  switch (state_) {
    case State::kHoming:
      return HomingTwist();
    case State::kExploreFirst:
    case State::kExplore: {
      if (leg_.kind != LegKind::kExplore) {
        if (!NotBefore(now_ms_, retry_ms_) || !NextExploreLeg(ReplanReason::kNewLeg)) return {};
        if (state_ != State::kExploreFirst && state_ != State::kExplore) return {};
      }
      // A leg ends when its goal's neighbourhood has been seen, not when the
      // goal is reached: the next frontier is chosen while still moving.
      const bool timed_out = Elapsed(leg_.start_ms) >= config_.leg_timeout_ms;
      const double open = control::OpenArea_m2(View(), &coverage_, leg_.goal,
                                               config_.explore.sense_radius_m,
                                               config_.explore.frontier.classes);
      if (follower_.arrived() || timed_out || open < config_.leg_done_fraction * leg_.gain_m2) {
        ++counters_.explore_legs;
        ++round_legs_;
        if (timed_out) blacklist_.push_back(leg_.goal);
        ClearLeg();
        if (!NextExploreLeg(ReplanReason::kNewLeg)) return {};
        if (state_ != State::kExploreFirst && state_ != State::kExplore) return {};
      }
      return Follow();
    }
    case State::kGoToFood: {
      if (leg_.kind != LegKind::kSite) {
        NextSite(ReplanReason::kNewLeg);
        if (state_ != State::kGoToFood) return {};
      }
      if (follower_.arrived()) {
        FoodSite* site = sites_.Find(leg_.site);
        if (site != nullptr && ambient_.light_near()) {
          StartHoming(site->id);
          return HomingTwist();
        }
        ++counters_.food_missed;
        if (site != nullptr && ++site->misses >= config_.max_misses) sites_.Remove(site->id);
        ClearLeg();
        NextSite(ReplanReason::kNewLeg);
        return {};
      }
      if (Elapsed(leg_.start_ms) >= config_.leg_timeout_ms) {
        AbandonLeg();
        return {};
      }
      return Follow();
    }
    case State::kReturnToNest: {
      if (leg_.kind != LegKind::kNest) {
        if (!NotBefore(now_ms_, retry_ms_)) return {};
        StartReturn(ReplanReason::kNewLeg);
        if (leg_.kind != LegKind::kNest) return {};
      }
      // The drop-off pose is only as good as the estimate: never drop off
      // on an estimate localisation itself does not trust.
      if (follower_.arrived()) {
        if (!dropoff_sure_) {
          StartRelocalise();
          return {};
        }
        if (sites_.carried() == 0) {  // everything was missed: straight on
          StartRound(ReplanReason::kNewLeg);
          return {};
        }
        StartPause(State::kDropOff, 0, false);
        return {};
      }
      if (Elapsed(leg_.start_ms) >= config_.leg_timeout_ms) {
        leg_.start_ms = now_ms_;
        Replan(ReplanReason::kNewLeg);
      }
      return Follow();
    }
    default:
      return {};
  }
}

Twist Mission::Follow() {
  const WheelCommand last = limiter_.last();
  const Twist current = control::TwistFromWheels(last.left, last.right, config_.drive);
  control::FollowOutput f = follower_.Update(pose_, current);
  const bool following = f.mode == control::FollowMode::kTrack ||
                         f.mode == control::FollowMode::kTurn ||
                         f.mode == control::FollowMode::kFinal;
  // Not right after avoidance: it pushed the robot off on purpose, and the
  // path is fine again once the obstacle is passed.
  if (following && !recently_avoiding_ && f.cross_track_m > config_.off_path_m &&
      Elapsed(last_off_path_ms_) >= config_.off_path_interval_ms) {
    last_off_path_ms_ = now_ms_;
    if (!Replan(ReplanReason::kOffPath)) return {};
    f = follower_.Update(pose_, current);
  }
  out_.follow = f.mode;
  if (f.remaining_m < leg_.best_remaining_m - config_.progress_m) {
    leg_.best_remaining_m = f.remaining_m;
    leg_.progress_ms = now_ms_;
  } else if (following && Elapsed(leg_.progress_ms) >= config_.progress_ms) {
    StartUnstuck();
    return {};
  }
  return f.twist;
}

void Mission::UseRoute(const Leg& leg, const control::Route& route, ReplanReason why) {
  leg_ = leg;
  leg_.best_remaining_m = 1e9;
  leg_.progress_ms = now_ms_;
  follower_.SetPath(route.points);
  ++path_version_;
  CountReplan(why);
}

bool Mission::StartLeg(LegKind kind, Point2 goal, ReplanReason why, int site) {
  const auto route = planner_.Plan(Pos(pose_), goal);
  if (!route) {
    ++counters_.route_failures;
    return false;
  }
  Leg leg;
  leg.kind = kind;
  leg.goal = goal;
  leg.site = site;
  leg.start_ms = now_ms_;
  UseRoute(leg, *route, why);
  return true;
}

bool Mission::Replan(ReplanReason why) {
  if (leg_.kind == LegKind::kNone) return false;
  const auto route = planner_.Plan(Pos(pose_), leg_.goal);
  if (!route) {
    ++counters_.route_failures;
    AbandonLeg();
    return false;
  }
  UseRoute(leg_, *route, why);
  return true;
}

void Mission::ClearLeg() {
  leg_ = Leg{};
  follower_.Clear();
}

void Mission::AbandonLeg() {
  const Leg leg = leg_;
  ClearLeg();
  retry_ms_ = now_ms_ + kRetryMs;
  switch (leg.kind) {
    case LegKind::kExplore:
      blacklist_.push_back(leg.goal);
      break;
    case LegKind::kSite:
      ++counters_.food_missed;
      if (FoodSite* s = sites_.Find(leg.site); s != nullptr && ++s->misses >= config_.max_misses) {
        sites_.Remove(s->id);
      }
      if (state_ == State::kGoToFood) NextSite(ReplanReason::kNewLeg);
      break;
    default:
      break;
  }
}

bool Mission::NextExploreLeg(ReplanReason why) {
  if (state_ == State::kExplore &&
      (round_legs_ >= config_.round_explore_legs ||
       Elapsed(round_explore_start_ms_) >= config_.round_explore_ms)) {
    StartTour(why);
    return false;
  }
  const planning::OccupancyView view = View();
  for (int attempt = 0; attempt < 2; ++attempt) {
    frontiers_ = control::FindFrontiers(view, &coverage_, config_.explore.frontier);
    auto target = control::ChooseFrontier(frontiers_, view, coverage_, planner_, pose_,
                                          config_.explore, blacklist_);
    if (target) {
      Leg leg;
      leg.kind = LegKind::kExplore;
      leg.goal = target->goal;
      leg.gain_m2 = target->gain_m2;
      leg.start_ms = now_ms_;
      UseRoute(leg, target->route, why);
      return true;
    }
    if (state_ == State::kExplore) {
      StartTour(why);
      return false;
    }
    // Searching for the first food and nothing left unseen: look again (a
    // lamp may have been passed while the estimate was off).
    if (attempt == 0 && (coverage_.seen_count() > 0 || !blacklist_.empty())) {
      coverage_.Clear();
      blacklist_.clear();
      covered_once_ = false;
      ++counters_.coverage_resets;
      MarkCoverage();
    }
  }
  retry_ms_ = now_ms_ + kRetryMs;
  return false;
}

void Mission::StartRound(ReplanReason why) {
  ClearLeg();
  // StartRound -> explore -> tour -> nothing reachable -> StartRound: stop
  // the cycle here and try again after a pause.
  if (in_round_start_) {
    retry_ms_ = now_ms_ + kRetryMs;
    task_state_ = sites_.empty() ? State::kExploreFirst : State::kExplore;
    Enter(task_state_);
    return;
  }
  in_round_start_ = true;
  round_legs_ = 0;
  round_explore_start_ms_ = now_ms_;
  if (sites_.empty()) {
    round_started_ = false;
    task_state_ = State::kExploreFirst;
    Enter(State::kExploreFirst);
  } else {
    task_state_ = State::kExplore;
    Enter(State::kExplore);
  }
  NextExploreLeg(why);
  in_round_start_ = false;
}

// Sites that cannot be reached from here, or from which the nest cannot, are
// left out of this round (counted as misses) rather than blocking it.
void Mission::StartTour(ReplanReason why) {
  ClearLeg();
  task_state_ = State::kGoToFood;
  Enter(State::kGoToFood);
  std::vector<int> ids;
  for (const FoodSite& s : sites_.all()) {
    if (!s.carried) ids.push_back(s.id);
  }
  const Point2 here = Pos(pose_), nest = config_.nest.centre;
  std::vector<int> reachable;
  std::vector<double> from_robot, to_nest;
  for (int id : ids) {
    const Point2 p = sites_.Find(id)->position;
    const double a = planner_.Cost(here, p), b = planner_.Cost(p, nest);
    if (a == planning::kNoPath || b == planning::kNoPath) {
      ++counters_.food_missed;
      continue;
    }
    reachable.push_back(id);
    from_robot.push_back(a);
    to_nest.push_back(b);
  }
  tour_.clear();
  if (reachable.empty()) {
    StartReturn(why);
    return;
  }
  const size_t n = reachable.size();
  planning::CostMatrix between(n, std::vector<double>(n, 0));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i != j) {
        between[i][j] = planner_.Cost(sites_.Find(reachable[i])->position,
                                      sites_.Find(reachable[j])->position);
      }
    }
  }
  const RoundOrder order = PlanRoundOrder(from_robot, to_nest, between);
  for (int k : order.order) tour_.push_back(reachable[static_cast<size_t>(k)]);
  NextSite(why);
}

void Mission::NextSite(ReplanReason why) {
  while (!tour_.empty()) {
    const int id = tour_.front();
    tour_.erase(tour_.begin());
    const FoodSite* s = sites_.Find(id);
    if (s == nullptr || s->carried) continue;
    if (StartLeg(LegKind::kSite, s->position, why, id)) return;
    ++counters_.food_missed;
  }
  // Nothing to deliver (every site missed): no point going home.
  if (sites_.carried() == 0) {
    StartRound(why);
    return;
  }
  StartReturn(why);
}

void Mission::StartReturn(ReplanReason why) {
  ClearLeg();
  tour_.clear();
  task_state_ = State::kReturnToNest;
  if (state_ != State::kReturnToNest) Enter(State::kReturnToNest);
  if (!StartLeg(LegKind::kNest, config_.nest.centre, why)) retry_ms_ = now_ms_ + kRetryMs;
}

void Mission::StartHoming(int site) {
  if (state_ != State::kHoming) task_state_ = state_;
  homing_site_ = site;
  best_light_ = ambient_.min_value();
  best_light_at_ = Pos(pose_);
  light_seen_ms_ = now_ms_;
  rising_ = 0;
  follower_.Clear();
  Enter(State::kHoming);
}

Twist Mission::HomingTwist() {
  const FoodSensing& fs = config_.food_sensing;
  if (in_.has_ambient) {
    const uint16_t v = ambient_.min_value();
    if (v < best_light_) {
      best_light_ = v;
      best_light_at_ = Pos(pose_);
    }
    if (v < fs.detect_below) light_seen_ms_ = now_ms_;
    if (ambient_.at_food()) {
      StartPause(State::kPickUp, homing_site_, false);
      return {};
    }
    // A new lamp that turns out to be a site already carried: not food.
    if (homing_site_ == 0) {
      const Point2 here = Pos(pose_);
      const auto lamp = ambient_.lamp_estimate();
      for (const FoodSite& site : sites_.all()) {
        const double d = Dist(site.position, here);
        const bool shining = lamp && Dist(site.position, *lamp) < config_.merge_radius_m &&
                             d < config_.known_light_radius_m;
        if (site.carried && (d < config_.merge_radius_m || shining)) {
          ignore_.push_back({here, now_ms_ + config_.ignore_ms});
          Resume(task_state_, ReplanReason::kNewLeg);
          return {};
        }
      }
    }
    // Clearly past the brightest point, after getting close: the lamp is
    // behind; take it there (a dim lamp may never read below pickup_below).
    const int margin = std::max(15, best_light_ / 5);
    rising_ = v > best_light_ + margin && !follower_.has_path() ? rising_ + 1 : 0;
    if (best_light_ < fs.pickup_below + 40 && rising_ >= 3 &&
        Dist(best_light_at_, Pos(pose_)) > 0.03) {
      StartPause(State::kPickUp, homing_site_, false);
      return {};
    }
  }
  if (Elapsed(state_ms_) >= config_.homing_timeout_ms || Elapsed(light_seen_ms_) >= kLightLostMs) {
    ignore_.push_back({best_light_at_, now_ms_ + config_.ignore_ms});
    Resume(task_state_, ReplanReason::kNewLeg);
    return {};
  }
  // Phototaxis goes straight for the light; when a wall stands between the
  // robot and where the lamp seems to be, follow a route there instead.
  const WheelCommand last = limiter_.last();
  const Twist current = control::TwistFromWheels(last.left, last.right, config_.drive);
  const auto lamp = ambient_.lamp_estimate();
  if (lamp && !planner_.Clear(Pos(pose_), *lamp)) {
    const bool stale = !follower_.has_path() ||
                       (Dist(*lamp, homing_goal_) > 0.05 && Elapsed(homing_plan_ms_) >= kRetryMs);
    if (stale) {
      if (const auto route = planner_.Plan(Pos(pose_), *lamp)) {
        follower_.SetPath(route->points);
        ++path_version_;
        CountReplan(ReplanReason::kNewLeg);
        homing_goal_ = *lamp;
        homing_plan_ms_ = now_ms_;
      }
    }
    if (follower_.has_path() && !follower_.arrived()) {
      const control::FollowOutput f = follower_.Update(pose_, current);
      out_.follow = f.mode;
      return f.twist;
    }
  } else if (follower_.has_path()) {
    follower_.Clear();
  }
  const auto heading = ambient_.light_heading_rad();
  if (!heading) return {0.02, 0};
  const double rel = khep::WrapAngle(*heading - pose_.theta_rad);
  constexpr double kTurnInPlaceRad = 0.6;
  if (std::fabs(rel) > kTurnInPlaceRad) return {0, std::copysign(1.2, rel)};
  return {config_.homing_m_s * (1 - 0.5 * std::fabs(rel) / kTurnInPlaceRad), 2.0 * rel};
}

void Mission::StartPause(State pause, int site, bool key_press) {
  if (pause == State::kPickUp) {
    if (state_ != State::kHoming && Driving()) task_state_ = state_;
    pause_site_ = site;
    pause_key_ = key_press;
    // The lamp itself (not where the robot happened to cross the threshold,
    // which depends on the direction it came from); the operator's key
    // press means "here".
    const auto lamp = ambient_.lamp_estimate();
    pause_at_ = !key_press && lamp ? *lamp : Pos(pose_);
  }
  pause_pose_ = pose_;
  follower_.Clear();
  Enter(pause);
}

void Mission::FinishPickUp() {
  FoodSite* site = pause_site_ != 0 ? sites_.Find(pause_site_) : nullptr;
  if (site == nullptr) site = sites_.Near(pause_at_, config_.merge_radius_m);
  const bool is_new = site == nullptr;
  if (is_new) site = &sites_.Add(pause_at_, now_ms_);
  if (site->carried) {  // e.g. a key press at food already on board
    Resume(task_state_, ReplanReason::kNewLeg);
    return;
  }
  if (is_new || pause_key_) {
    site->position = pause_at_;
  } else {  // a running mean settles the estimate instead of chasing the last one
    constexpr double kNew = 0.3;
    site->position = {(1 - kNew) * site->position.x_m + kNew * pause_at_.x_m,
                      (1 - kNew) * site->position.y_m + kNew * pause_at_.y_m};
  }
  site->carried = true;
  site->misses = 0;
  ++site->pickups;
  ++counters_.pickups;
  out_.pick_up = PickUp{now_ms_, site->id, site->position, is_new, pause_key_};
  const int id = site->id;
  tour_.erase(std::remove(tour_.begin(), tour_.end(), id), tour_.end());
  ambient_.ResetFlags();
  if (!round_started_) {
    round_started_ = true;
    StartRound(ReplanReason::kFoodCollected);
    return;
  }
  Resume(task_state_, ReplanReason::kFoodCollected);
}

// The carried food is delivered as a whole; the sites light up again for
// the next round, whose exploration leg comes first.
void Mission::FinishDropOff() {
  const int food = sites_.carried();
  counters_.food_delivered += food;
  ++counters_.rounds;
  DropOff d;
  d.t_ms = now_ms_;
  d.pose = pause_pose_;
  d.nest_distance_m = Dist(Pos(pause_pose_), config_.nest.centre);
  d.food = food;
  d.round = counters_.rounds;
  drop_offs_.push_back(d);
  out_.drop_off = d;
  sites_.ReleaseAll();
  StartRound(ReplanReason::kDropOff);
}

// Turn away from the side the IR says is more crowded.
void Mission::StartUnstuck() {
  unstuck_resume_ = state_;
  const control::IrSignals s = baseline_.Signals(in_.ir);
  const int left = s[0] + s[1] + s[2], right = s[3] + s[4] + s[5];
  unstuck_.Start(now_ms_, in_.left_pulses, in_.right_pulses, left > right ? -1 : 1);
  ++counters_.unstuck;
  ++leg_.unstucks;
  Enter(State::kUnstuck);
}

Twist Mission::UnstuckStep() {
  const control::IrSignals s = baseline_.Signals(in_.ir);
  const auto& stop = config_.avoidance.stop;
  const bool rear_blocked = s[6] >= stop[6] || s[7] >= stop[7];
  const Twist t = unstuck_.Update(now_ms_, in_.left_pulses, in_.right_pulses, rear_blocked);
  if (unstuck_.phase() != control::UnstuckPhase::kDone) return t;
  unstuck_.Clear();
  if (leg_.unstucks >= config_.max_leg_unstucks && unstuck_resume_ != State::kRelocalise) {
    AbandonLeg();
  }
  Resume(unstuck_resume_, ReplanReason::kUnstuck);
  return {};
}

void Mission::StartRelocalise() {
  reloc_resume_ = state_;
  saved_leg_ = leg_;
  ClearLeg();
  ++counters_.relocalisations;
  reloc_attempts_ = 0;
  Enter(State::kRelocalise);
  StartWallBout();
}

// One bout: follow the wall the IR sees now, or seek one straight ahead.
void Mission::StartWallBout() {
  const control::IrSignals s = baseline_.Signals(in_.ir);
  const bool sees = control::WallFollower::SeesWall(s, config_.wall_follow.seen_signal);
  wall_.Start(in_.left_pulses, in_.right_pulses, sees ? control::WallFollower::NearerSide(s) : 0);
  reloc_phase_ = RelocPhase::kWalls;
  phase_start_ms_ = now_ms_;
}

Twist Mission::RelocaliseStep() {
  if (confident_ && Elapsed(confidence_since_ms_) >= config_.confident_ms) {
    ClearLeg();
    leg_ = saved_leg_;
    Resume(reloc_resume_, ReplanReason::kLowConfidence);
    return {};
  }
  if (reloc_phase_ == RelocPhase::kWalls) {
    if (!wall_.done() && Elapsed(phase_start_ms_) < config_.relocalise_bout_ms) {
      return wall_.Update(baseline_.Signals(in_.ir), in_.left_pulses, in_.right_pulses);
    }
    // Still lost after that much wall: give up, or try another wall.
    if (++reloc_attempts_ >= config_.relocalise_attempts) {
      ++counters_.relocalise_failures;
      ClearLeg();
      leg_ = saved_leg_;
      Resume(reloc_resume_, ReplanReason::kLowConfidence);
      return {};
    }
    reloc_phase_ = RelocPhase::kTurnAway;
    turn_sign_ = wall_.side() > 0 ? -1 : 1;  // away from the wall followed
    turn_left0_ = in_.left_pulses;
    turn_right0_ = in_.right_pulses;
    phase_start_ms_ = now_ms_;
  }
  const double dl = control::PulseDelta(in_.left_pulses, turn_left0_) * config_.drive.mm_per_pulse * 1e-3;
  const double dr = control::PulseDelta(in_.right_pulses, turn_right0_) * config_.drive.mm_per_pulse * 1e-3;
  const double turned = std::fabs(dr - dl) / config_.drive.wheel_base_m;
  const double rate = config_.relocalise_turn_rad_s;
  const uint32_t timeout_ms = static_cast<uint32_t>(2 * config_.relocalise_turn_rad / rate * 1000);
  if (turned < config_.relocalise_turn_rad && Elapsed(phase_start_ms_) < timeout_ms) {
    return {0, turn_sign_ * rate};
  }
  wall_.Start(in_.left_pulses, in_.right_pulses, 0);  // straight on to another wall
  reloc_phase_ = RelocPhase::kWalls;
  phase_start_ms_ = now_ms_;
  return wall_.Update(baseline_.Signals(in_.ir), in_.left_pulses, in_.right_pulses);
}

// Back to an interrupted state, always with a fresh route from wherever the
// robot is now (the interruption moved it, or moved its estimate).
void Mission::Resume(State s, ReplanReason why) {
  switch (s) {
    case State::kExploreFirst:
    case State::kExplore:
      Enter(round_started_ ? (s == State::kExploreFirst ? State::kExplore : s) : State::kExploreFirst);
      task_state_ = state_;
      if (leg_.kind == LegKind::kExplore && Replan(why)) return;
      ClearLeg();
      NextExploreLeg(why);
      return;
    case State::kGoToFood:
      StartTour(why);
      return;
    case State::kReturnToNest:
      Enter(State::kReturnToNest);
      StartReturn(why);
      return;
    case State::kHoming:
      Enter(State::kHoming);
      light_seen_ms_ = now_ms_;
      return;
    case State::kRelocalise:
      (void)why;
      Enter(State::kRelocalise);
      ClearLeg();
      StartWallBout();  // after an unstuck manoeuvre: the IR decides afresh
      return;
    default:
      Enter(s);
      return;
  }
}

}  // namespace khep::task
