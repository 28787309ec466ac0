#include "envs/gridworld/gridworld.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <queue>
#include <sstream>

#include "engine/files.hpp"
#include "engine/input_error.hpp"

namespace fedrl {
namespace {
constexpr int kDr[4] = {-1, 1, 0, 0};
constexpr int kDc[4] = {0, 0, 1, -1};

}  // namespace

Maze parse_maze(const std::string& text, const std::string& file) {
  Maze m;
  m.name = file_stem(file);
  std::istringstream in(text);
  std::string line;
  int lineno = 0, rows = 0, sources = 0, goals = 0, last_line = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty() && line[0] == '#') continue;
    if (line.empty() && rows == Maze::kSize) continue;  // trailing blank lines
    last_line = lineno;
    if (rows == Maze::kSize)
      throw InputError(
          input_message(file, lineno, "", "exactly 10 maze rows", "an extra row \"" + line + "\""));
    if (static_cast<int>(line.size()) != Maze::kSize)
      throw InputError(input_message(file, lineno, "", "a row of 10 cells",
                                     fmt::format("{} characters", line.size())));
    for (int c = 0; c < Maze::kSize; ++c) {
      const char ch = line[c];
      if (ch != '.' && ch != 'X' && ch != 'S' && ch != 'G')
        throw InputError(
            input_message(file, lineno, "",
                          fmt::format("a cell character '.', 'X', 'S' or 'G' (column {})", c + 1),
                          fmt::format("'{}'", ch)));
      if (ch == 'S') {
        ++sources;
        m.source_row = rows;
        m.source_col = c;
      }
      if (ch == 'G') {
        ++goals;
        m.goal_row = rows;
        m.goal_col = c;
      }
      m.cells.push_back(static_cast<Cell>(ch));
    }
    ++rows;
  }
  if (rows != Maze::kSize)
    throw InputError(input_message(file, last_line, "", "10 maze rows", std::to_string(rows)));
  if (sources != 1)
    throw InputError(input_message(file, 0, "", "exactly one source 'S'", std::to_string(sources)));
  if (goals != 1)
    throw InputError(input_message(file, 0, "", "exactly one goal 'G'", std::to_string(goals)));
  // The goal must be reachable from the source through non-hell cells.
  std::vector<char> seen(Maze::kSize * Maze::kSize, 0);
  std::queue<std::pair<int, int>> q;
  q.push({m.source_row, m.source_col});
  seen[m.source_row * Maze::kSize + m.source_col] = 1;
  bool reached = false;
  while (!q.empty()) {
    auto [r, c] = q.front();
    q.pop();
    if (r == m.goal_row && c == m.goal_col) {
      reached = true;
      break;
    }
    for (int a = 0; a < 4; ++a) {
      const int rr = r + kDr[a], cc = c + kDc[a];
      if (!m.inside(rr, cc) || m.at(rr, cc) == Cell::kHell || seen[rr * Maze::kSize + cc]) continue;
      seen[rr * Maze::kSize + cc] = 1;
      q.push({rr, cc});
    }
  }
  if (!reached)
    throw InputError(input_message(file, 0, "", "a goal reachable from the source",
                                   "no path avoiding hell cells"));
  return m;
}

Maze load_maze(const std::string& path) {
  return parse_maze(read_input_file(path, "a maze file"), path);
}

GridWorld::GridWorld(Maze maze) : GridWorld(std::make_shared<const Maze>(std::move(maze))) {}

GridWorld::GridWorld(std::shared_ptr<const Maze> maze) : maze_(std::move(maze)) { obs_.index = 0; }

int GridWorld::sonar_state(int r, int c) const {
  int idx = 0;
  for (int a = 0; a < 4; ++a) {
    const int rr = r + kDr[a], cc = c + kDc[a];
    int digit = 0;  // hell or outside
    if (maze_->inside(rr, cc)) {
      const Cell k = maze_->at(rr, cc);
      digit = k == Cell::kHell ? 0 : (k == Cell::kGoal ? 2 : 1);
    }
    idx = idx * 3 + digit;
  }
  return idx;
}

void GridWorld::reset(Rng&) {
  row_ = maze_->source_row;
  col_ = maze_->source_col;
  obs_.index = sonar_state(row_, col_);
}

StepResult GridWorld::step(int action, Rng&) {
  const int rr = row_ + kDr[action], cc = col_ + kDc[action];
  const bool opposite = objective_ == Objective::kOpposite;
  StepResult r;
  if (!maze_->inside(rr, cc)) {  // leaving the grid: -1 under both objectives
    r.reward = -1.0;
    r.done = true;
    return r;
  }
  const Cell k = maze_->at(rr, cc);
  const int before = std::abs(row_ - maze_->goal_row) + std::abs(col_ - maze_->goal_col);
  row_ = rr;
  col_ = cc;
  obs_.index = sonar_state(row_, col_);
  if (k == Cell::kHell) {
    r.reward = opposite ? 1.0 : -1.0;
    r.done = true;
  } else if (k == Cell::kGoal) {
    r.reward = opposite ? -1.0 : 1.0;
    r.done = true;
    r.win = true;
  } else {
    const int after = std::abs(row_ - maze_->goal_row) + std::abs(col_ - maze_->goal_col);
    r.reward = opposite ? 0.0 : (after < before ? 0.1 : -0.1);
  }
  return r;
}

std::unique_ptr<Environment> GridWorld::clone() const { return std::make_unique<GridWorld>(*this); }

}  // namespace fedrl
