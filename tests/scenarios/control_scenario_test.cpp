// The control tasks as a scenario builds them: per-agent physical constants (a list, or a
// distribution drawn per agent from its own stream), the time limit, and bad values refused
// with the key named.
#include <doctest/doctest.h>

#include "envs/classic_control/acrobot.hpp"
#include "envs/classic_control/cartpole.hpp"
#include "envs/classic_control/pendulum.hpp"
#include "test_util.hpp"

using namespace fedrl;
using fedrl::test::load_error;
using fedrl::test::scenario_from;

namespace {
const char* kCartPole = "[federation]\nn_agents = 4\n[env]\nkind = \"cartpole\"\n";

double pole(const Scenario& s, int i) {
  const auto env = s.task->make(i);
  return dynamic_cast<const CartPole&>(*env).config().length;
}
}  // namespace

TEST_CASE("control tasks: constants per agent, from a list or drawn per agent") {
  const Scenario d = scenario_from(kCartPole);
  for (int i = 0; i < 4; ++i) CHECK(pole(d, i) == 0.5);  // Gymnasium's default
  const Scenario l =
      scenario_from(kCartPole, {"cartpole.length=[\"0.3\", \"0.5\", \"0.7\", \"0.9\"]"});
  CHECK(pole(l, 0) == 0.3);
  CHECK(pole(l, 3) == 0.9);
  // A distribution: each agent its own draw, within the bounds, the same for the same seed, and
  // agent i's draw does not depend on how many agents there are.
  const std::vector<std::string> u = {"cartpole.length=uniform(0.25,1.0)"};
  const Scenario a = scenario_from(kCartPole, u), b = scenario_from(kCartPole, u);
  std::vector<std::string> more = u;
  more.push_back("federation.n_agents=9");
  const Scenario c = scenario_from(kCartPole, more);
  std::vector<std::string> other = u;
  other.push_back("run.seed=2");
  const Scenario e = scenario_from(kCartPole, other);
  for (int i = 0; i < 4; ++i) {
    CHECK(pole(a, i) >= 0.25);
    CHECK(pole(a, i) < 1.0);
    CHECK(pole(a, i) == pole(b, i));
    CHECK(pole(a, i) == pole(c, i));
  }
  CHECK(pole(a, 0) != pole(a, 1));
  CHECK(pole(a, 0) != pole(e, 0));
  // Other tasks' constants.
  const Scenario p = scenario_from("[federation]\nn_agents = 2\n[env]\nkind = \"pendulum\"\n",
                                   {"pendulum.m=[\"1.0\", \"2.0\"]"});
  CHECK(dynamic_cast<const Pendulum&>(*p.task->make(1)).config().m == 2.0);
  const Scenario r = scenario_from("[federation]\nn_agents = 2\n[env]\nkind = \"acrobot\"\n",
                                   {"acrobot.link_mass_2=0.5"});
  CHECK(dynamic_cast<const Acrobot&>(*r.task->make(0)).config().link_mass_2 == 0.5);
}

TEST_CASE("control tasks: the time limit is the task's own, or env.max_steps") {
  const Scenario d = scenario_from(kCartPole);
  CHECK(d.max_steps() == 500);
  CHECK(dynamic_cast<const CartPole&>(*d.task->make(0)).config().max_episode_steps == 500);
  const Scenario s = scenario_from(kCartPole, {"env.max_steps=200"});
  CHECK(s.max_steps() == 200);
  CHECK(dynamic_cast<const CartPole&>(*s.task->make(0)).config().max_episode_steps == 200);
  CHECK(scenario_from("[env]\nkind = \"pendulum\"\n").max_steps() == 200);
  CHECK(scenario_from("").max_steps() == 100);  // GridWorld's cap
}

TEST_CASE("control tasks: bad constants are refused with the key named") {
  CHECK(load_error(kCartPole, {"cartpole.masspole=0"}) ==
        "--set: cartpole.masspole: expected values in (0, inf] (every value the distribution can "
        "draw), found \"0\", which draws values in [0, 0]");
  // uniform(0, 1) can draw 0: no mass.
  CHECK(load_error(kCartPole, {"cartpole.masscart=uniform(0,1)"})
            .find("cartpole.masscart: expected values in (0, inf]") != std::string::npos);
  CHECK(load_error(kCartPole, {"cartpole.length=[\"0.5\", \"0.6\", \"0.7\"]"}) ==
        "--set: cartpole.length: expected 1 value or 4 values (one per agent), found 3 values");
  CHECK(load_error(kCartPole, {"cartpole.gravity=heavy"})
            .find("cartpole.gravity: expected a number >= 0 or a distribution") !=
        std::string::npos);
  CHECK(load_error(kCartPole, {"cartpole.force_mag=-1"}).find("found \"-1\"") != std::string::npos);
  // A gravity of 0 is allowed (>= 0).
  CHECK(load_error(kCartPole, {"cartpole.gravity=0"}) == "");
}
