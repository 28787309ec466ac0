#include "envs/gridworld/gridworld.hpp"

#include <doctest/doctest.h>

#include <filesystem>
#include <set>
#include <string>

#include "engine/input_error.hpp"
#include "engine/rng.hpp"
#include "scenarios/scenario.hpp"
#include "test_util.hpp"

using namespace fedrl;

namespace {
const char* kOpen =
    "S.........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    "..........\n"
    ".........G\n";

std::string error_of(const std::string& text) {
  return test::input_error_of([&] { parse_maze(text, "m.txt"); });
}

std::vector<Maze> shipped_mazes() {
  std::vector<Maze> out;
  for (int i = 0; i < 12; ++i) {
    char name[64];
    std::snprintf(name, sizeof name, "/envs/gridworld/mazes/maze%02d.txt", i);
    out.push_back(load_maze(data_root() + name));
  }
  return out;
}
}  // namespace

TEST_CASE("maze parser rejects bad mazes with file and line") {
  CHECK(error_of(kOpen).empty());
  std::string t = kOpen;
  t[3] = '?';
  CHECK(error_of(t) ==
        "m.txt:1: expected a cell character '.', 'X', 'S' or 'G' (column 4), "
        "found '?'");
  CHECK(error_of("S...\n").find("m.txt:1: expected a row of 10 cells, found 4 characters") == 0);
  std::string nine = kOpen;
  nine = nine.substr(11);  // drop the first row (and with it the source)
  CHECK(error_of(nine).find("expected 10 maze rows, found 9") != std::string::npos);
  std::string nogoal = kOpen;
  nogoal[nogoal.find('G')] = '.';
  CHECK(error_of(nogoal) == "m.txt: expected exactly one goal 'G', found 0");
  std::string twosrc = kOpen;
  twosrc[1] = 'S';
  CHECK(error_of(twosrc) == "m.txt: expected exactly one source 'S', found 2");
  // A wall of hell cuts the goal off.
  std::string walled = kOpen;
  for (int c = 0; c < 10; ++c) walled[5 * 11 + c] = 'X';
  CHECK(error_of(walled) ==
        "m.txt: expected a goal reachable from the source, found no path avoiding hell cells");
  std::string extra = std::string(kOpen) + "..........\n";
  CHECK(error_of(extra).find("m.txt:11: expected exactly 10 maze rows") == 0);
  // Comments and a trailing blank line are fine.
  CHECK(error_of(std::string("# a comment\n") + kOpen + "\n").empty());
}

TEST_CASE("SONAR state encodes the four neighbours; outside counts as hell") {
  std::string t = kOpen;
  t[1 * 11 + 0] = 'X';  // below the source
  GridWorld g(parse_maze(t, "m.txt"));
  Rng rng(1);
  g.reset(rng);
  // up: outside (0), down: hell (0), right: free (1), left: outside (0).
  CHECK(g.observation().index == ((0 * 3 + 0) * 3 + 1) * 3 + 0);
  // Next to the goal: at (9, 8), right neighbour is the goal.
  CHECK(g.sonar_state(9, 8) == ((1 * 3 + 0) * 3 + 2) * 3 + 1);
  CHECK(g.sonar_state(5, 5) == 40);  // all free: 1111 in base 3
}

TEST_CASE("rewards: closer +0.1, farther -0.1, hell and leaving -1, goal +1 and a win") {
  std::string t = kOpen;
  t[1 * 11 + 1] = 'X';
  GridWorld g(parse_maze(t, "m.txt"));
  Rng rng(1);
  g.reset(rng);
  StepResult r = g.step(kRight, rng);
  CHECK(r.reward == doctest::Approx(0.1));
  CHECK_FALSE(r.done);
  r = g.step(kLeft, rng);
  CHECK(r.reward == doctest::Approx(-0.1));
  r = g.step(kUp, rng);  // leaving the grid
  CHECK(r.reward == -1.0);
  CHECK(r.done);
  CHECK_FALSE(r.win);
  g.reset(rng);
  g.step(kRight, rng);
  r = g.step(kDown, rng);  // into hell at (1, 1)
  CHECK(r.reward == -1.0);
  CHECK(r.done);
  // Walk to the goal along the bottom row.
  g.reset(rng);
  for (int i = 0; i < 9; ++i) g.step(kDown, rng);
  for (int i = 0; i < 8; ++i) CHECK(g.step(kRight, rng).reward == doctest::Approx(0.1));
  r = g.step(kRight, rng);
  CHECK(r.reward == 1.0);
  CHECK(r.win);
  CHECK(r.done);
}

TEST_CASE("the opposite objective: goal -1, hell +1, leaving -1, free 0") {
  std::string t = kOpen;
  t[1 * 11 + 1] = 'X';
  GridWorld g(parse_maze(t, "m.txt"));
  g.set_objective(Objective::kOpposite);
  Rng rng(1);
  g.reset(rng);
  CHECK(g.step(kRight, rng).reward == 0.0);
  CHECK(g.step(kDown, rng).reward == 1.0);
  g.reset(rng);
  CHECK(g.step(kUp, rng).reward == -1.0);
  g.reset(rng);
  for (int i = 0; i < 9; ++i) g.step(kDown, rng);
  for (int i = 0; i < 8; ++i) g.step(kRight, rng);
  const StepResult r = g.step(kRight, rng);
  CHECK(r.reward == -1.0);
  CHECK(r.win);
}

TEST_CASE("the twelve shipped mazes load, and one reactive policy solves them all") {
  const auto mazes = shipped_mazes();
  REQUIRE(mazes.size() == 12);
  std::set<std::pair<int, int>> goals;
  std::vector<std::set<int>> states(mazes.size());
  for (std::size_t m = 0; m < mazes.size(); ++m) {
    GridWorld g(mazes[m]);
    goals.insert({g.maze().goal_row, g.maze().goal_col});
    // The rule: step onto an adjacent goal; else right if free; else down; else left; else up.
    // It is a function of the SONAR state only, so a unified tabular policy can represent it.
    Rng rng(1);
    g.reset(rng);
    bool won = false;
    for (int step = 0; step < 100 && !won; ++step) {
      const int s = g.observation().index;
      states[m].insert(s);
      const int digit[4] = {s / 27, (s / 9) % 3, (s / 3) % 3, s % 3};  // up, down, right, left
      int a = -1;
      for (int d = 0; d < 4 && a < 0; ++d)
        if (digit[d] == 2) a = d;
      for (int d : {kRight, kDown, kLeft, kUp})
        if (a < 0 && digit[d] == 1) a = d;
      REQUIRE(a >= 0);
      const StepResult r = g.step(a, rng);
      REQUIRE_FALSE((r.done && !r.win));
      won = r.win;
    }
    CHECK_MESSAGE(won, "maze ", m, " is not solved by the reactive rule");
  }
  CHECK(goals.size() >= 10);  // goals are spread over the grid
  // The states met along the solving paths differ between mazes.
  std::set<std::set<int>> distinct(states.begin(), states.end());
  CHECK(distinct.size() == 12);
}
