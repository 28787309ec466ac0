#include "envs/environment.hpp"

#include "engine/check.hpp"

namespace fedrl {

StepResult Environment::step_continuous(const double*, Rng&) {
  FEDRL_CHECK(false && "step_continuous: not a task with continuous actions");
  return {};
}

}  // namespace fedrl
