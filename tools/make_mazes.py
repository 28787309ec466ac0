#!/usr/bin/env python3
"""Generates the twelve shipped GridWorld mazes (envs/gridworld/mazes/*.txt).

Design: each maze has a monotone (right/down) corridor from the source to the goal, walled by
hell. Wherever the corridor turns down, the cell to its right is hell, so one reactive SONAR
policy ("step onto an adjacent goal; else right if free; else down if free; else left; else up")
solves every maze: the tasks are compatible and a unified policy exists, and the corridor states
(straight runs, turns) recur in every maze, so a policy learned in one maze transfers in part to
the others (what ComA-FedRL's cross-evaluation relies on). Off the corridor, cells are free with
a maze-specific probability (pockets and open patches), so the SONAR states that occur also
differ between mazes. Goals are spread over the grid. Deterministic (fixed seed); rerun only to
redesign the set.
"""
import random
import sys

N = 10
SPECS = [  # (source, goal, probability that an off-corridor cell is free); twelve goals
    ((0, 0), (9, 9), 0.25), ((0, 2), (7, 9), 0.20), ((1, 0), (9, 6), 0.30),
    ((0, 0), (5, 8), 0.15), ((2, 1), (8, 8), 0.35), ((0, 4), (9, 8), 0.20),
    ((0, 0), (8, 3), 0.25), ((3, 0), (9, 4), 0.20), ((0, 1), (4, 9), 0.30),
    ((1, 1), (9, 5), 0.15), ((0, 5), (6, 9), 0.25), ((4, 2), (7, 7), 0.20),
]


def rule(grid, r, c):
    moves = [(-1, 0), (1, 0), (0, 1), (0, -1)]  # up, down, right, left
    def kind(dr, dc):
        rr, cc = r + dr, c + dc
        if not (0 <= rr < N and 0 <= cc < N):
            return 'X'
        return grid[rr][cc]
    for i, (dr, dc) in enumerate(moves):
        if kind(dr, dc) == 'G':
            return (dr, dc)
    for dr, dc in [(0, 1), (1, 0), (0, -1), (-1, 0)]:
        if kind(dr, dc) in '.S':
            return (dr, dc)
    return (0, 1)


def follows(grid, src, goal):
    r, c = src
    for _ in range(100):
        dr, dc = rule(grid, r, c)
        r, c = r + dr, c + dc
        if not (0 <= r < N and 0 <= c < N) or grid[r][c] == 'X':
            return False
        if (r, c) == goal:
            return True
    return False


def make(rng, src, goal, free):
    for _ in range(10000):
        moves = ['R'] * (goal[1] - src[1]) + ['D'] * (goal[0] - src[0])
        rng.shuffle(moves)
        path = [src]
        for m in moves:
            r, c = path[-1]
            path.append((r, c + 1) if m == 'R' else (r + 1, c))
        grid = [['.' if rng.random() < free else 'X' for _ in range(N)] for _ in range(N)]
        for (r, c) in path:
            grid[r][c] = '.'
        for i, m in enumerate(moves):
            r, c = path[i]
            if m == 'D' and c + 1 < N:
                grid[r][c + 1] = 'X'
        grid[src[0]][src[1]] = 'S'
        grid[goal[0]][goal[1]] = 'G'
        if follows(grid, src, goal):
            return grid
    sys.exit('no maze for %s' % (src,))


def main():
    rng = random.Random(20261212)
    for i, (src, goal, free) in enumerate(SPECS):
        grid = make(rng, src, goal, free)
        with open('envs/gridworld/mazes/maze%02d.txt' % i, 'w') as f:
            f.write('# fedrl GridWorld maze %02d: S source, G goal, X hell, . free\n' % i)
            for row in grid:
                f.write(''.join(row) + '\n')


if __name__ == '__main__':
    main()
