#!/usr/bin/python3
"""The paper's GridWorld FedRL job written the way a Python researcher would: NumPy arrays for
the tabular softmax policies, a Python loop over agents and steps, REINFORCE with Adam, and the
smoothing average over all agents after every episode. No simulated clock, no network.

It reads the same mazes (envs/gridworld/mazes/), has the same rewards and SONAR states and
the same hyperparameters as scenarios/paper/gridworld-fedrl.toml (12 agents x 1000 episodes,
max 100 steps, lr 1.25, gamma 0.95, Adam 0.9/0.999/1e-8, linear alpha schedule over 100 rounds
down to 1/12). Its random numbers are NumPy's, so its runs are not fedrl's bit for bit; its
learning is to be compared (the win ratio it prints). It is the reference of
tools/compare_numpy.sh, which times it beside `fedrl run` as whole processes.

Usage: /usr/bin/python3 tools/numpy_reference.py [--agents N] [--episodes E] [--seed S]
Prints the training win ratio over all episodes, over the last 100 episodes of each agent, and
the evaluation win ratio (100 episodes per agent after training).
"""
import argparse
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
MAZES = os.path.join(HERE, "..", "scenarios", "gridworld", "mazes")
SIZE = 10
DR = (-1, 1, 0, 0)  # up, down, right, left
DC = (0, 0, 1, -1)
N_STATES, N_ACTIONS = 81, 4


def load_maze(path):
    rows = [line.rstrip("\r\n") for line in open(path) if not line.startswith("#")]
    rows = [r for r in rows if r][:SIZE]
    grid = np.array([list(r) for r in rows])
    (sr,), (sc,) = np.nonzero(grid == "S")
    (gr,), (gc,) = np.nonzero(grid == "G")
    return grid, (int(sr), int(sc)), (int(gr), int(gc))


def sonar_table(grid):
    """SONAR state of every cell: the neighbours up, down, right, left as base-3 digits
    (0 hell or outside, 1 free or source, 2 goal)."""
    table = np.zeros((SIZE, SIZE), dtype=np.int64)
    for r in range(SIZE):
        for c in range(SIZE):
            idx = 0
            for a in range(4):
                rr, cc = r + DR[a], c + DC[a]
                digit = 0
                if 0 <= rr < SIZE and 0 <= cc < SIZE:
                    k = grid[rr, cc]
                    digit = 0 if k == "X" else (2 if k == "G" else 1)
                idx = idx * 3 + digit
            table[r, c] = idx
    return table


class GridWorld:
    def __init__(self, path):
        self.grid, self.source, self.goal = load_maze(path)
        self.sonar = sonar_table(self.grid)

    def reset(self):
        self.r, self.c = self.source
        return self.sonar[self.r, self.c]

    def step(self, a):
        rr, cc = self.r + DR[a], self.c + DC[a]
        if not (0 <= rr < SIZE and 0 <= cc < SIZE):
            return None, -1.0, True, False  # left the grid
        before = abs(self.r - self.goal[0]) + abs(self.c - self.goal[1])
        self.r, self.c = rr, cc
        k = self.grid[rr, cc]
        s = self.sonar[rr, cc]
        if k == "X":
            return s, -1.0, True, False
        if k == "G":
            return s, 1.0, True, True
        after = abs(rr - self.goal[0]) + abs(cc - self.goal[1])
        return s, (0.1 if after < before else -0.1), False, False


def softmax(x):
    z = np.exp(x - x.max())
    return z / z.sum()


def run_episode(env, theta, rng, max_steps, greedy=False):
    s = env.reset()
    states, actions, rewards = [], [], []
    win = False
    for _ in range(max_steps):
        p = softmax(theta[s])
        a = int(np.argmax(p)) if greedy else int(rng.choice(N_ACTIONS, p=p))
        s2, rew, done, win = env.step(a)
        states.append(s)
        actions.append(a)
        rewards.append(rew)
        if done:
            break
        s = s2
    return states, actions, rewards, win


def reinforce_gradient(theta, states, actions, rewards, gamma):
    g = np.zeros(len(rewards))
    acc = 0.0
    for t in reversed(range(len(rewards))):
        acc = rewards[t] + gamma * acc
        g[t] = acc
    grad = np.zeros_like(theta)
    for s, a, gt in zip(states, actions, g):
        p = softmax(theta[s])
        onehot = np.zeros(N_ACTIONS)
        onehot[a] = 1.0
        grad[s] += gt * (onehot - p)
    return grad


class Adam:
    def __init__(self, shape, lr, b1=0.9, b2=0.999, eps=1e-8):
        self.m = np.zeros(shape)
        self.v = np.zeros(shape)
        self.t = 0
        self.lr, self.b1, self.b2, self.eps = lr, b1, b2, eps

    def step(self, theta, grad):  # gradient ascent
        self.t += 1
        self.m = self.b1 * self.m + (1 - self.b1) * grad
        self.v = self.b2 * self.v + (1 - self.b2) * grad * grad
        mhat = self.m / (1 - self.b1**self.t)
        vhat = self.v / (1 - self.b2**self.t)
        return theta + self.lr * mhat / (np.sqrt(vhat) + self.eps)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--agents", type=int, default=12)
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-steps", type=int, default=100)
    ap.add_argument("--lr", type=float, default=1.25)
    ap.add_argument("--gamma", type=float, default=0.95)
    ap.add_argument("--alpha-t", type=float, default=100.0)
    ap.add_argument("--eval-episodes", type=int, default=100)
    args = ap.parse_args()

    t0 = time.time()
    rng = np.random.default_rng(args.seed)
    files = sorted(f for f in os.listdir(MAZES) if f.endswith(".txt"))
    envs = [GridWorld(os.path.join(MAZES, files[i % len(files)])) for i in range(args.agents)]
    n = args.agents
    thetas = [np.zeros((N_STATES, N_ACTIONS)) for _ in range(n)]
    opts = [Adam((N_STATES, N_ACTIONS), args.lr) for _ in range(n)]
    wins = np.zeros((n, args.episodes), dtype=bool)

    for k in range(1, args.episodes + 1):
        for i in range(n):
            states, actions, rewards, win = run_episode(envs[i], thetas[i], rng, args.max_steps)
            wins[i, k - 1] = win
            grad = reinforce_gradient(thetas[i], states, actions, rewards, args.gamma)
            thetas[i] = opts[i].step(thetas[i], grad)
        if n > 1:  # the smoothing average: alpha x_i + beta sum_{j != i} x_j
            floor = 1.0 / n
            alpha = min(1.0, max(floor, 1.0 - (1.0 - floor) * k / args.alpha_t))
            beta = (1.0 - alpha) / (n - 1)
            total = np.sum(thetas, axis=0)
            thetas = [alpha * x + beta * (total - x) for x in thetas]

    eval_wins = 0
    for i in range(n):
        for _ in range(args.eval_episodes):
            eval_wins += run_episode(envs[i], thetas[i], rng, args.max_steps)[3]
    last = min(100, args.episodes)
    print(f"numpy reference: {n} agents x {args.episodes} episodes in {time.time() - t0:.2f} s")
    print(f"training win ratio          {wins.mean():.3f}")
    print(f"training win ratio, last {last} {wins[:, -last:].mean():.3f}")
    if args.eval_episodes > 0:
        print(f"evaluation win ratio        {eval_wins / (n * args.eval_episodes):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
