// The classic-control tasks (env.kind = cartpole | acrobot | mountain_car | pendulum, SPEC 12):
// Gymnasium's tasks with every physical constant settable per agent (a number, or a distribution
// drawn for each agent from its own stream), so that agents federate over physically different
// systems. The time limit is env.max_steps, or (0) the task's own (500, 500, 200, 200); an episode
// that reaches it is truncated, not failed.
#include <limits>

#include "envs/classic_control/acrobot.hpp"
#include "envs/classic_control/cartpole.hpp"
#include "envs/classic_control/mountain_car.hpp"
#include "envs/classic_control/pendulum.hpp"
#include "envs/task.hpp"

namespace fedrl {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// One constant: its key, and where in the task's config it goes.
template <class Config>
struct Constant {
  const char* key;
  double Config::*field;
  bool positive;  // > 0 (else >= 0)
};

// A task whose agents' configs differ only in the constants drawn for them.
template <class Config, class Env>
class ControlTask final : public Task {
 public:
  // worst_step: the lowest reward of one step (the worst return is max_steps times it).
  ControlTask(const TaskConfig& cfg, const std::vector<Constant<Config>>& constants,
              int default_steps, double worst_step)
      : worst_step_(worst_step) {
    const ParamSet& p = cfg.params;
    const int steps = static_cast<int>(p.get_int("env.max_steps"));
    max_steps_ = steps > 0 ? steps : default_steps;
    configs_.assign(static_cast<std::size_t>(cfg.n_agents), Config{});
    for (Config& c : configs_) c.max_episode_steps = max_steps_;
    for (const Constant<Config>& k : constants) {
      const std::vector<double> v =
          per_agent_constants(p, k.key, cfg.n_agents, cfg.seed, 0.0, k.positive, kInf);
      for (std::size_t i = 0; i < configs_.size(); ++i) configs_[i].*k.field = v[i];
    }
  }
  int max_steps() const override { return max_steps_; }
  std::optional<double> worst_return() const override { return worst_step_ * max_steps_; }
  std::unique_ptr<Environment> make(int agent) const override {
    return std::make_unique<Env>(configs_.at(static_cast<std::size_t>(agent)));
  }

 private:
  std::vector<Config> configs_;  // per agent
  int max_steps_ = 0;
  double worst_step_;
};

const std::vector<Constant<CartPoleConfig>> kCartPole = {
    {"cartpole.gravity", &CartPoleConfig::gravity, false},
    {"cartpole.masscart", &CartPoleConfig::masscart, true},
    {"cartpole.masspole", &CartPoleConfig::masspole, true},
    {"cartpole.length", &CartPoleConfig::length, true},
    {"cartpole.force_mag", &CartPoleConfig::force_mag, false}};
const std::vector<Constant<AcrobotConfig>> kAcrobot = {
    {"acrobot.link_length_1", &AcrobotConfig::link_length_1, true},
    {"acrobot.link_length_2", &AcrobotConfig::link_length_2, true},
    {"acrobot.link_mass_1", &AcrobotConfig::link_mass_1, true},
    {"acrobot.link_mass_2", &AcrobotConfig::link_mass_2, true}};
const std::vector<Constant<MountainCarConfig>> kMountainCar = {
    {"mountain_car.force", &MountainCarConfig::force, false},
    {"mountain_car.gravity", &MountainCarConfig::gravity, false}};
const std::vector<Constant<PendulumConfig>> kPendulum = {{"pendulum.g", &PendulumConfig::g, false},
                                                         {"pendulum.m", &PendulumConfig::m, true},
                                                         {"pendulum.l", &PendulumConfig::l, true}};
}  // namespace

ParamSpecs cartpole_params() {
  return {per_agent_spec("cartpole.gravity", "9.8", "m/s^2", "cartpole: gravity (>= 0)"),
          per_agent_spec("cartpole.masscart", "1.0", "kg", "cartpole: the cart's mass (> 0)"),
          per_agent_spec("cartpole.masspole", "0.1", "kg", "cartpole: the pole's mass (> 0)"),
          per_agent_spec("cartpole.length", "0.5", "m",
                         "cartpole: half the pole's length, to its centre of mass (> 0)"),
          per_agent_spec("cartpole.force_mag", "10.0", "N",
                         "cartpole: the push of an action, +force_mag or -force_mag (>= 0)")};
}

ParamSpecs acrobot_params() {
  return {
      per_agent_spec("acrobot.link_length_1", "1.0", "m",
                     "acrobot: the first link's length "
                     "(> 0)"),
      per_agent_spec("acrobot.link_length_2", "1.0", "m",
                     "acrobot: the second link's length (> 0; as in Gymnasium it enters "
                     "neither the dynamics nor the termination)"),
      per_agent_spec("acrobot.link_mass_1", "1.0", "kg",
                     "acrobot: the first link's mass "
                     "(> 0)"),
      per_agent_spec("acrobot.link_mass_2", "1.0", "kg", "acrobot: the second link's mass (> 0)")};
}

ParamSpecs mountain_car_params() {
  return {per_agent_spec("mountain_car.force", "0.001", "",
                         "mountain_car: the velocity change of full throttle per step (>= 0)"),
          per_agent_spec("mountain_car.gravity", "0.0025", "",
                         "mountain_car: the slope's pull, -gravity cos(3 position) per step "
                         "(>= 0)")};
}

ParamSpecs pendulum_params() {
  return {per_agent_spec("pendulum.g", "10.0", "m/s^2", "pendulum: gravity (>= 0)"),
          per_agent_spec("pendulum.m", "1.0", "kg", "pendulum: the mass (> 0)"),
          per_agent_spec("pendulum.l", "1.0", "m", "pendulum: the length (> 0)")};
}

std::unique_ptr<Task> make_cartpole_task(const TaskConfig& cfg) {
  return std::make_unique<ControlTask<CartPoleConfig, CartPole>>(cfg, kCartPole, 500, 0.0);
}
std::unique_ptr<Task> make_acrobot_task(const TaskConfig& cfg) {
  return std::make_unique<ControlTask<AcrobotConfig, Acrobot>>(cfg, kAcrobot, 500, -1.0);
}
std::unique_ptr<Task> make_mountain_car_task(const TaskConfig& cfg) {
  return std::make_unique<ControlTask<MountainCarConfig, MountainCar>>(cfg, kMountainCar, 200,
                                                                       -1.0);
}
std::unique_ptr<Task> make_pendulum_task(const TaskConfig& cfg) {
  return std::make_unique<ControlTask<PendulumConfig, Pendulum>>(cfg, kPendulum, 200, -16.2736044);
}

}  // namespace fedrl
