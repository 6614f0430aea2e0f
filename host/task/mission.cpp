#include "khep/task/mission.hpp"

#include <algorithm>
#include <optional>

namespace khep::task {

using control::Twist;

const char* ToString(State s) {
  switch (s) {
    case State::kIdle:
      return "idle";
    case State::kExploreFirst:
      return "explore_first";
    case State::kHoming:
      return "homing";
    case State::kPickUp:
      return "pick_up";
    case State::kExplore:
      return "explore";
    case State::kGoToFood:
      return "go_to_food";
    case State::kReturnToNest:
      return "return_to_nest";
    case State::kDropOff:
      return "drop_off";
    case State::kRelocalise:
      return "relocalise";
    case State::kUnstuck:
      return "unstuck";
  }
  return "?";
}

const char* ToString(ReplanReason r) {
  switch (r) {
    case ReplanReason::kNewLeg:
      return "new_leg";
    case ReplanReason::kFoodCollected:
      return "food_collected";
    case ReplanReason::kDropOff:
      return "drop_off";
    case ReplanReason::kOffPath:
      return "off_path";
    case ReplanReason::kLowConfidence:
      return "low_confidence";
    case ReplanReason::kUnstuck:
      return "unstuck";
    case ReplanReason::kMapChanged:
      return "map_changed";
  }
  return "?";
}

namespace {

constexpr uint32_t kNominalStepMs = 20;  // KHEP_TELEMETRY_PERIOD_MS

}  // namespace

Mission::Mission(const MissionConfig& config, const mapping::MapImage& map)
    : ctx_(config),
      avoidance_(config.avoidance),
      stall_(config.stall),
      relocalise_(config),
      unstuck_(config) {
  SetMap(map);
  map_changed_ = false;
  state_ = ctx_.planner.has_map() ? State::kExploreFirst : State::kIdle;
}

void Mission::SetMap(const mapping::MapImage& map) {
  ctx_.SetMap(map);
  map_changed_ = true;
  if (state_ == State::kIdle && ctx_.planner.has_map()) state_ = State::kExploreFirst;
}

bool Mission::Driving() const {
  return state_ == State::kExploreFirst || state_ == State::kHoming || state_ == State::kExplore ||
         state_ == State::kGoToFood || state_ == State::kReturnToNest;
}

void Mission::Enter(State s) {
  state_ = s;
  state_ms_ = ctx_.now_ms;
  stall_.Reset();
}

bool Mission::Ignored(Point2 p) const {
  for (const IgnoreZone& z : ctx_.ignore) {
    if (!NotBefore(ctx_.now_ms, z.until_ms) &&
        Distance_m(z.at, p) < ctx_.config.known_light_radius_m) {
      return true;
    }
  }
  return false;
}

bool Mission::NewLamp() const {
  const MissionConfig& config = ctx_.config;
  const Point2 here = ctx_.here();
  if (Ignored(here)) return false;
  // Near a known site its own light explains what the sensors see.
  for (const FoodSite& s : ctx_.sites.all()) {
    if (Distance_m(s.position, here) < config.known_light_radius_m) return false;
  }
  const auto lamp = ctx_.ambient.lamp_estimate();
  return !lamp || (ctx_.sites.Near(*lamp, config.merge_radius_m) == nullptr && !Ignored(*lamp));
}

Outputs Mission::Step(const Inputs& in) {
  const MissionConfig& config = ctx_.config;
  const uint32_t dt = started_ ? control::ElapsedMs(in.t_ms, ctx_.now_ms) : kNominalStepMs;
  const uint32_t now_ms = in.t_ms;
  ctx_.now_ms = now_ms;
  ctx_.in = in;
  ctx_.pose = in.estimate.pose;
  ctx_.out = Outputs{};
  if (!started_) {
    started_ = true;
    state_ms_ = now_ms;
    trust_.Start(in.estimate.confident, now_ms);
    ctx_.retry_ms = now_ms;
  }
  trust_.Update(config, in.estimate, in.left_pulses, in.right_pulses, now_ms);
  // Sensing first, so every decision below sees this sample.
  trust_.NoteWall(config,
                  control::WallFollower::SeesWall(in.ir_signal, config.wall_follow.seen_signal),
                  now_ms);
  const control::StuckReason stuck =
      stall_.Update(now_ms, ctx_.limiter.last(), in.left_pulses, in.right_pulses, in.ir);
  if (in.has_ambient) ctx_.ambient.Update(in.ambient, ctx_.pose);
  ctx_.MarkCoverage();
  ctx_.ignore.erase(
      std::remove_if(ctx_.ignore.begin(), ctx_.ignore.end(),
                     [now_ms](const IgnoreZone& z) { return NotBefore(now_ms, z.until_ms); }),
      ctx_.ignore.end());

  if (in.key_press) {
    ++ctx_.counters.key_presses;
    if (Driving()) {
      const FoodSite* s = ctx_.sites.Near(ctx_.here(), config.merge_radius_m);
      StartPickUp(s ? s->id : 0, true);
    }
  }
  // A new map invalidates the route, not the goal.
  if (map_changed_ && Driving()) {
    map_changed_ = false;
    if (ctx_.leg.kind != LegKind::kNone) Replan(ReplanReason::kMapChanged);
  }

  bool use_avoidance = false;
  Twist want = Decide(stuck, &use_avoidance);
  if (use_avoidance) {
    const control::AvoidanceOutput a = avoidance_.Apply(in.ir_signal, want, now_ms);
    want = a.twist;
    ctx_.out.avoiding = a.active;
    recently_avoiding_ = a.recently_active;
    ctx_.counters.avoidance_steps += a.active;
  } else {
    recently_avoiding_ = false;
  }
  Outputs& out = ctx_.out;
  out.wheels = ctx_.limiter.Limit(control::CommandFromTwist(want, config.drive), dt);

  ctx_.counters.food_known = static_cast<int>(ctx_.sites.all().size());
  ctx_.counters.food_carried = ctx_.sites.carried();
  out.state = state_;
  out.state_name = ToString(state_);
  if (ctx_.leg.kind != LegKind::kNone && state_ != State::kHoming) out.goal = ctx_.leg.goal;
  out.path_version = ctx_.path_version;
  out.counters = ctx_.counters;
  return out;
}

// Driving states check safety first, then localisation, then food.
Twist Mission::Decide(control::StuckReason stuck, bool* use_avoidance) {
  switch (state_) {
    case State::kIdle:
      return {};
    case State::kPickUp:
      if (pick_up_.approaching()) {
        const Twist t = pick_up_.Approach(ctx_);
        if (pick_up_.approaching()) {
          *use_avoidance = true;  // the light may point past a wall
          return t;
        }
        state_ms_ = ctx_.now_ms;  // the pause starts at the lamp
        return {};
      }
      if (pick_up_.Due(ctx_, state_ms_)) FinishPickUp();
      return {};
    case State::kDropOff:
      if (drop_off_.Due(ctx_, state_ms_)) {
        drop_off_.Finish(ctx_);
        if (return_on_) {
          return_on_ = false;
          ++ctx_.counters.returns_completed;
        }
        StartRound(ReplanReason::kDropOff);
      }
      return {};
    case State::kUnstuck: {
      const UnstuckState::Step s = unstuck_.Update(ctx_);
      if (s.done) {
        if (s.abandon_leg) AbandonLeg();
        Resume(unstuck_.resume_state(), ReplanReason::kUnstuck);
      }
      return s.twist;
    }
    case State::kRelocalise: {
      if (stuck != control::StuckReason::kNone) {
        StartUnstuck();
        return {};
      }
      *use_avoidance = true;
      const RelocaliseState::Step s = relocalise_.Update(ctx_, trust_);
      ctx_.out.relocalise = relocalise_.status();
      if (s.done) Resume(relocalise_.resume_state(), ReplanReason::kLowConfidence);
      return s.twist;
    }
    default:
      break;
  }

  if (stuck != control::StuckReason::kNone) {
    StartUnstuck();
    return {};
  }
  if (trust_.Lost(ctx_.config, ctx_.now_ms)) {
    StartRelocalise();
    return {};
  }
  *use_avoidance = true;
  if (state_ != State::kHoming && ctx_.ambient.light_near()) {
    // Passing over a known uncollected site: take it. A light that comes
    // from no known site is a new lamp: home on it. Known sites are visited
    // in tour order, not homed on from afar.
    const FoodSite* under = ctx_.sites.Near(ctx_.here(), ctx_.config.merge_radius_m);
    if (ctx_.ambient.at_food() && under != nullptr && !under->carried) {
      StartPickUp(under->id, false);
      return {};
    }
    if (under == nullptr && NewLamp()) {
      if (ctx_.ambient.at_food()) {
        StartPickUp(0, false);
        return {};
      }
      StartHoming(0);
    }
  }
  return DecideDriving();
}

Twist Mission::DecideDriving() {
  const MissionConfig& config = ctx_.config;
  switch (state_) {
    case State::kHoming:
      return Homing();
    case State::kExploreFirst:
    case State::kExplore: {
      const auto exploring = [this] {
        return state_ == State::kExploreFirst || state_ == State::kExplore;
      };
      if (ctx_.leg.kind != LegKind::kExplore) {
        if (!NotBefore(ctx_.now_ms, ctx_.retry_ms) || !NextExploreLeg(ReplanReason::kNewLeg)) {
          return {};
        }
        if (!exploring()) return {};
      }
      if (explore_.LegDone(ctx_)) {
        if (!NextExploreLeg(ReplanReason::kNewLeg)) return {};
        if (!exploring()) return {};
      }
      return Follow();
    }
    case State::kGoToFood: {
      if (ctx_.leg.kind != LegKind::kSite) {
        NextSite(ReplanReason::kNewLeg);
        if (state_ != State::kGoToFood) return {};
      }
      if (ctx_.follower.arrived()) {
        if (const std::optional<int> site = go_to_food_.Arrive(ctx_)) {
          StartHoming(*site);
          return Homing();
        }
        NextSite(ReplanReason::kNewLeg);
        return {};
      }
      if (ctx_.Elapsed(ctx_.leg.start_ms) >= config.leg_timeout_ms) {
        AbandonLeg();
        return {};
      }
      return Follow();
    }
    case State::kReturnToNest: {
      if (ctx_.leg.kind != LegKind::kNest) {
        if (!NotBefore(ctx_.now_ms, ctx_.retry_ms)) return {};
        StartReturn(ReplanReason::kNewLeg);
        if (ctx_.leg.kind != LegKind::kNest) return {};
      }
      if (ctx_.follower.arrived()) {
        if (to_launch_) {  // at the wall: cross again
          to_launch_ = false;
          if (!ctx_.StartLeg(LegKind::kNest, config.nest.centre, ReplanReason::kNewLeg)) {
            ctx_.retry_ms = ctx_.now_ms + kRetryMs;
          }
          return {};
        }
        DropOffState::Arrival arrival = DropOffState::OnArrival(
            trust_.dropoff_sure(), trust_.dropoff_settling(), ctx_.sites.carried());
        if (arrival == DropOffState::Arrival::kWait) {
          if (!waiting_) {
            waiting_ = true;
            wait_ms_ = ctx_.now_ms;
          }
          // Jumps that go on while it stands still: not settling after all.
          if (ctx_.Elapsed(wait_ms_) < 2 * config.dropoff_settled_ms) return {};
          arrival = DropOffState::Arrival::kRetry;
        }
        waiting_ = false;
        switch (arrival) {
          case DropOffState::Arrival::kRetry:
          case DropOffState::Arrival::kWait:
            if (RetryReturn()) Retry();
            break;
          case DropOffState::Arrival::kNextRound:
            StartRound(ReplanReason::kNewLeg);
            break;
          case DropOffState::Arrival::kDropOff:
            StartDropOff();
            break;
        }
        return {};
      }
      if (ctx_.Elapsed(ctx_.leg.start_ms) >= config.leg_timeout_ms) {
        ctx_.leg.start_ms = ctx_.now_ms;
        Replan(ReplanReason::kNewLeg);
      }
      return Follow();
    }
    default:
      return {};
  }
}

Twist Mission::Follow() {
  const MissionConfig& config = ctx_.config;
  const Twist current = ctx_.CommandedTwist();
  control::FollowOutput f = ctx_.follower.Update(ctx_.pose, current);
  const bool following = f.mode == control::FollowMode::kTrack ||
                         f.mode == control::FollowMode::kTurn ||
                         f.mode == control::FollowMode::kFinal;
  // Not right after avoidance: it pushed the robot off on purpose, and the
  // path is fine again once the obstacle is passed.
  if (following && !recently_avoiding_ && f.cross_track_m > config.off_path_m &&
      ctx_.Elapsed(last_off_path_ms_) >= config.off_path_interval_ms) {
    last_off_path_ms_ = ctx_.now_ms;
    if (!Replan(ReplanReason::kOffPath)) return {};
    f = ctx_.follower.Update(ctx_.pose, current);
  }
  ctx_.out.follow = f.mode;
  Leg& leg = ctx_.leg;
  if (f.remaining_m < leg.best_remaining_m - config.progress_m) {
    leg.best_remaining_m = f.remaining_m;
    leg.progress_ms = ctx_.now_ms;
  } else if (following && ctx_.Elapsed(leg.progress_ms) >= config.progress_ms) {
    StartUnstuck();
    return {};
  }
  return f.twist;
}

bool Mission::Replan(ReplanReason why) {
  if (ctx_.leg.kind == LegKind::kNone) return false;
  const auto route = ctx_.planner.Plan(ctx_.here(), ctx_.leg.goal, ctx_.BudgetFor(ctx_.leg.kind));
  if (!route) {
    ++ctx_.counters.route_failures;
    AbandonLeg();
    return false;
  }
  ctx_.UseRoute(ctx_.leg, *route, why);
  return true;
}

void Mission::AbandonLeg() {
  const Leg leg = ctx_.leg;
  ctx_.ClearLeg();
  ctx_.retry_ms = ctx_.now_ms + kRetryMs;
  switch (leg.kind) {
    case LegKind::kExplore:
      explore_.Blacklist(leg.goal);
      break;
    case LegKind::kSite:
      GoToFoodState::CountMiss(ctx_, leg.site);
      if (state_ == State::kGoToFood) NextSite(ReplanReason::kNewLeg);
      break;
    default:
      break;
  }
}

bool Mission::NextExploreLeg(ReplanReason why) {
  switch (explore_.StartNextLeg(ctx_, state_ == State::kExplore, why)) {
    case ExploreState::NextLeg::kStarted:
      return true;
    case ExploreState::NextLeg::kRoundDone:
      StartTour(why);
      return false;
    case ExploreState::NextLeg::kNone:
      break;
  }
  return false;
}

void Mission::StartRound(ReplanReason why) {
  ctx_.ClearLeg();
  // StartRound -> explore -> tour -> nothing reachable -> StartRound: stop
  // the cycle here and try again after a pause.
  if (in_round_start_) {
    ctx_.retry_ms = ctx_.now_ms + kRetryMs;
    task_state_ = ctx_.sites.empty() ? State::kExploreFirst : State::kExplore;
    Enter(task_state_);
    return;
  }
  in_round_start_ = true;
  explore_.StartRound(ctx_.now_ms);
  if (ctx_.sites.empty()) {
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

void Mission::StartTour(ReplanReason why) {
  ctx_.ClearLeg();
  task_state_ = State::kGoToFood;
  Enter(State::kGoToFood);
  if (!go_to_food_.PlanTour(ctx_)) {
    StartReturn(why);
    return;
  }
  NextSite(why);
}

void Mission::NextSite(ReplanReason why) {
  if (go_to_food_.StartNextSite(ctx_, why)) return;
  // Nothing to deliver (every site missed): no point going home.
  if (ctx_.sites.carried() == 0) {
    StartRound(why);
    return;
  }
  StartReturn(why);
}

void Mission::StartReturn(ReplanReason why) {
  // A return is one trip home with food on board, however often it is
  // interrupted (homing, pick-up, unstuck, relocalisation) and resumed.
  if (!return_on_ && ctx_.sites.carried() > 0) {
    return_on_ = true;
    return_retries_ = 0;
    ++ctx_.counters.returns_started;
  }
  ctx_.ClearLeg();
  to_launch_ = false;
  waiting_ = false;
  go_to_food_.Clear();
  task_state_ = State::kReturnToNest;
  if (state_ != State::kReturnToNest) Enter(State::kReturnToNest);
  if (!ctx_.StartLeg(LegKind::kNest, ctx_.config.nest.centre, why)) {
    ctx_.retry_ms = ctx_.now_ms + kRetryMs;
  }
}

bool Mission::RetryReturn() {
  if (!return_on_) return true;
  if (return_retries_ >= ctx_.config.return_max_retries) {
    return_on_ = false;
    ++ctx_.counters.returns_abandoned;
    StartRound(ReplanReason::kNewLeg);
    return false;
  }
  if (return_retries_++ == 0) ++ctx_.counters.returns_retried;
  ++ctx_.counters.return_retries;
  return true;
}

void Mission::Retry() {
  // A confident estimate that is not sure to be in the nest: back to the
  // best-seen wall near it, where the IR checks the pose, and across again.
  // Not confident: find a wall and follow it first (relocalise).
  if (trust_.confident()) {
    const std::optional<Point2> launch = DropOffState::LaunchPoint(ctx_);
    if (launch && Distance_m(*launch, ctx_.here()) > ctx_.config.follower.goal_tolerance_m &&
        ctx_.StartLeg(LegKind::kNest, *launch, ReplanReason::kNewLeg)) {
      to_launch_ = true;
      return;
    }
  }
  StartRelocalise();
}

void Mission::StartHoming(int site) {
  if (state_ != State::kHoming) task_state_ = state_;
  homing_.Start(ctx_, site);
  Enter(State::kHoming);
}

Twist Mission::Homing() {
  const HomingState::Step s = homing_.Update(ctx_, state_ms_);
  switch (s.verdict) {
    case HomingState::Verdict::kPickUp:
      StartPickUp(homing_.site(), false);
      break;
    case HomingState::Verdict::kGiveUp:
      Resume(task_state_, ReplanReason::kNewLeg);
      break;
    case HomingState::Verdict::kSteer:
      break;
  }
  return s.twist;
}

void Mission::StartPickUp(int site, bool key_press) {
  if (state_ != State::kHoming && Driving()) task_state_ = state_;
  pick_up_.Start(ctx_, site, key_press);
  ctx_.follower.Clear();
  Enter(State::kPickUp);
}

void Mission::FinishPickUp() {
  const std::optional<int> site = pick_up_.Finish(ctx_);
  if (!site) {  // already on board
    Resume(task_state_, ReplanReason::kNewLeg);
    return;
  }
  go_to_food_.Remove(*site);
  if (!round_started_) {
    round_started_ = true;
    StartRound(ReplanReason::kFoodCollected);
    return;
  }
  Resume(task_state_, ReplanReason::kFoodCollected);
}

void Mission::StartDropOff() {
  drop_off_.Start(ctx_.pose);
  ctx_.follower.Clear();
  Enter(State::kDropOff);
}

void Mission::StartUnstuck() {
  unstuck_.Start(ctx_, state_);
  Enter(State::kUnstuck);
}

void Mission::StartRelocalise() {
  relocalise_.Start(ctx_, state_);
  Enter(State::kRelocalise);
  relocalise_.StartBout(ctx_);
  ctx_.out.relocalise = relocalise_.status();
}

// Back to an interrupted state, always with a fresh route from wherever the
// robot is now (the interruption moved it, or moved its estimate).
void Mission::Resume(State s, ReplanReason why) {
  switch (s) {
    case State::kExploreFirst:
    case State::kExplore:
      Enter(round_started_ ? (s == State::kExploreFirst ? State::kExplore : s)
                           : State::kExploreFirst);
      task_state_ = state_;
      if (ctx_.leg.kind == LegKind::kExplore && Replan(why)) return;
      ctx_.ClearLeg();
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
      homing_.Resume(ctx_.now_ms);
      return;
    case State::kRelocalise:
      Enter(State::kRelocalise);
      ctx_.ClearLeg();
      relocalise_.StartBout(ctx_);  // after an unstuck manoeuvre: the IR decides afresh
      ctx_.out.relocalise = relocalise_.status();
      return;
    default:
      Enter(s);
      return;
  }
}

}  // namespace khep::task
