#include "line_walk.h"

namespace chdqn {

LineWalk::Obs LineWalk::reset(Rng& rng) {
  state_ = {rng.uniform(-0.5, 0.5)};
  clock_.restart();
  return observation();
}

StepResult<1> LineWalk::step(int action) {
  if (action < 0 || action >= kSpec.num_actions) throw_bad_action(kSpec.id, action, 2);
  clock_.check_can_step(kSpec.id);
  state_[0] += action == 1 ? 0.5 : -0.5;
  check_finite_state(kSpec.id, state_);
  const bool terminated = state_[0] > kGoal;
  const bool truncated = clock_.tick(terminated, kSpec.max_episode_steps);
  return {observation(), -1.0, terminated, truncated};
}

}  // namespace chdqn
