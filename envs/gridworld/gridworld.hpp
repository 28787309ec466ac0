// GridWorld (paper Sec. VII-A, SPEC section 5): a 10x10 maze with source, goal, hell and free
// cells; four actions; SONAR states (the kinds of the four neighbours, 3^4 = 81 states).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/environment.hpp"

namespace fedrl {

enum class Cell : char { kFree = '.', kHell = 'X', kSource = 'S', kGoal = 'G' };

struct Maze {
  static constexpr int kSize = 10;
  std::string name;         // the file stem
  std::vector<Cell> cells;  // row-major, kSize * kSize
  int source_row = 0, source_col = 0, goal_row = 0, goal_col = 0;
  Cell at(int r, int c) const { return cells[r * kSize + c]; }
  bool inside(int r, int c) const { return r >= 0 && r < kSize && c >= 0 && c < kSize; }
};

// Parses a maze file: kSize lines of kSize characters from ".XSG"; lines starting with '#'
// are comments. Throws InputError (file, line, what was expected and found) for a wrong size,
// an unknown character, a missing or repeated source or goal, or a goal the source cannot reach.
Maze parse_maze(const std::string& text, const std::string& file);
Maze load_maze(const std::string& path);

enum GridAction { kUp = 0, kDown = 1, kRight = 2, kLeft = 3 };

class GridWorld final : public Environment {
 public:
  static constexpr int kNumStates = 81;
  explicit GridWorld(Maze maze);
  // Agents in the same maze share it (read-only).
  explicit GridWorld(std::shared_ptr<const Maze> maze);
  std::string name() const override { return "gridworld:" + maze_->name; }
  int num_actions() const override { return 4; }
  int num_states() const override { return kNumStates; }
  void reset(Rng& rng) override;
  const Observation& observation() const override { return obs_; }
  StepResult step(int action, Rng& rng) override;
  void set_objective(Objective o) override { objective_ = o; }
  std::unique_ptr<Environment> clone() const override;

  const Maze& maze() const { return *maze_; }
  int row() const { return row_; }
  int col() const { return col_; }
  // SONAR state index of a position: neighbours up, down, right, left, each hell (or outside)
  // 0, free 1, goal 2, as base-3 digits with "up" most significant.
  int sonar_state(int r, int c) const;

 private:
  std::shared_ptr<const Maze> maze_;
  Objective objective_ = Objective::kNormal;
  int row_ = 0, col_ = 0;
  Observation obs_;
};

}  // namespace fedrl
