// The unstuck state: a stall (wheels driven, encoders still), saturated
// front IR, or no progress along a leg starts the back-off-and-turn
// manoeuvre (control/unstuck.hpp), turning away from the side the IR says is
// more crowded; then the interrupted state resumes with a fresh route. A leg
// that needs it max_leg_unstucks times is given up (unless the manoeuvre
// interrupted a relocalisation, which has no leg of its own).
#pragma once

#include "khep/control/unstuck.hpp"
#include "khep/task/mission_context.hpp"

namespace khep::task {

class UnstuckState {
 public:
  struct Step {
    control::Twist twist;
    bool done = false;         // over: resume resume_state()...
    bool abandon_leg = false;  // ...after giving up the current leg
  };

  explicit UnstuckState(const MissionConfig& config);

  // The manoeuvre interrupts `resume`; counted, also on the current leg.
  void Start(MissionContext& ctx, State resume);
  Step Update(MissionContext& ctx);

  State resume_state() const { return resume_; }

 private:
  control::Unstuck unstuck_;
  State resume_ = State::kExploreFirst;
};

}  // namespace khep::task
