#!/usr/bin/env python3
"""Gymnasium's four classic-control tasks (CartPole-v1, Acrobot-v1, MountainCar-v0, Pendulum-v1)
ported to plain NumPy in the style of Gymnasium's own Python code: one Python step() per call,
the state kept as a NumPy float64 array, math/np functions where Gymnasium uses them, float32
observations, and a TimeLimit-like wrapper for truncation. Its steps per second are what a Python
user of Gymnasium-style environments gets; it is the Python side of the speed comparison with
fedrl's C++ tasks. It has the bare environment classes and a time limit only: no spaces, no
action checks, no rendering and none of gym.make's other wrappers, so Gymnasium itself is, if
anything, slower.

Rate mode (the default) runs a uniform-random policy on each task, resetting when an episode is
terminated or truncated, and prints steps per second (only the stepping loop is timed, the
policy's draws and the resets in it included):

    /usr/bin/python3 tools/numpy_classic_control.py [--steps N] [--seed S] [--tasks LIST]

Check mode replays the reference trajectories step by step (the classic-control reference
folder with CartPole-v1.csv, Acrobot-v1.csv, MountainCar-v0.csv, Pendulum-v1.csv and the README
that defines their tolerances) and exits 1 if any row is outside them:

    /usr/bin/python3 tools/numpy_classic_control.py --check DIR

where DIR is the reference trajectories' folder. Each step is fed the state of row t-1 and the
action of row t and compared with row t: the state per component within tol * max(1, |b|)
(tol 1e-12, Acrobot 1e-10 with its angles compared modulo 2 pi), the reward exactly (Pendulum
within 1e-12 relative), both flags equal, the float32 observation equal or one ulp apart. The
reset rows' observations are checked the same way, and the random episodes' reset draws and
actions are regenerated from their seeds.

Needs only the standard library and NumPy (the system python3 with Debian's python3-numpy).
"""
import argparse
import csv
import math
import os
import platform
import sys
import time

import numpy as np

from numpy_envs import CartPoleEnv, wrap, bound, rk4, AcrobotEnv, MountainCarEnv, angle_normalize, PendulumEnv, TimeLimit  # noqa: F401


# ---------------------------------------------------------------------------------------------
# Task table
# ---------------------------------------------------------------------------------------------


class Task:
    def __init__(self, name, env_id, make, max_steps, n_actions, state_tol, angles, reward_tol,
                 ref_seed):
        self.name = name  # command-line name
        self.env_id = env_id  # Gymnasium id, also the reference file's stem
        self.make = make  # np_random -> environment
        self.max_steps = max_steps
        self.n_actions = n_actions  # None: continuous torque
        self.state_tol = state_tol
        self.angles = angles  # state components compared modulo 2 pi
        self.reward_tol = reward_tol  # None: exactly equal
        self.ref_seed = ref_seed  # seed of the reference file's random episodes

    def sample(self, rng):
        """Rate mode's uniform-random action."""
        if self.n_actions is None:
            return rng.uniform(-2.0, 2.0, size=1)
        return rng.integers(0, self.n_actions)

    def parse_action(self, text):
        if self.n_actions is None:
            return np.array([float(text)], dtype=np.float64)
        return int(text)

    def set_state(self, env, values, t):
        """Puts the state of row t into env, as if the episode had reached it by stepping
        (the recorded episodes never step past termination)."""
        if hasattr(env, "steps_beyond_terminated"):
            env.steps_beyond_terminated = None
        if self.env_id == "Acrobot-v1" and t == 0:
            env.state = np.array(values, dtype=np.float32)  # as reset() leaves it
        else:
            env.state = np.array(values, dtype=np.float64)


TASKS = [
    Task("cartpole", "CartPole-v1", CartPoleEnv, 500, 2, 1e-12, (), None, 101),
    Task("acrobot", "Acrobot-v1", AcrobotEnv, 500, 3, 1e-10, (0, 1), None, 102),
    Task("mountain_car", "MountainCar-v0", MountainCarEnv, 200, 3, 1e-12, (), None, 103),
    Task("pendulum", "Pendulum-v1", PendulumEnv, 200, None, 1e-12, (), 1e-12, 104),
]
TASK_BY_NAME = {task.name: task for task in TASKS}
REF_RANDOM_EPISODES = 20  # the reference files' first 20 episodes are random, the rest fixed


# ---------------------------------------------------------------------------------------------
# Check mode
# ---------------------------------------------------------------------------------------------


def read_reference(path):
    """Rows of a reference CSV as dicts with parsed fields."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        state_cols = [i for i, h in enumerate(header) if h.startswith("state_")]
        obs_cols = [i for i, h in enumerate(header) if h.startswith("obs_")]
        col = {h: i for i, h in enumerate(header)}
        rows = []
        for rec in reader:
            if not rec:
                continue
            rows.append({
                "episode": int(rec[col["episode"]]),
                "t": int(rec[col["t"]]),
                "action": rec[col["action"]],
                "state": [float(rec[i]) for i in state_cols],
                "obs": np.array([float(rec[i]) for i in obs_cols], dtype=np.float32),
                "reward": float(rec[col["reward"]]) if rec[col["reward"]] != "" else None,
                "terminated": rec[col["terminated"]] == "1",
                "truncated": rec[col["truncated"]] == "1",
            })
    return rows


def obs_ulps(a, b):
    """0 if the float32 arrays are equal, 1 if some component is one ulp apart and none
    further, 2 otherwise (a not a float32 array of b's shape included)."""
    if not isinstance(a, np.ndarray) or a.dtype != np.float32 or a.shape != b.shape:
        return 2
    if np.all(a == b):
        return 0
    up = np.nextafter(b, np.float32(np.inf))
    down = np.nextafter(b, np.float32(-np.inf))
    return 1 if np.all((a == b) | (a == up) | (a == down)) else 2


def check_task(task, path, max_report=5):
    """Replays one reference file step by step; returns (summary dict, failure messages)."""
    rows = read_reference(path)
    env = task.make(np.random.default_rng(0))
    wrapped = TimeLimit(env, task.max_steps)
    two_pi = 2.0 * math.pi
    stats = {"resets": 0, "steps": 0, "state_dev": 0.0, "state_scaled": 0.0, "reward_dev": 0.0,
             "obs_1ulp": 0, "failures": 0}
    messages = []

    def fail(row, what):
        stats["failures"] += 1
        if len(messages) < max_report:
            messages.append("episode %d t %d: %s" % (row["episode"], row["t"], what))

    prev = None
    for row in rows:
        t = row["t"]
        if t == 0:
            # The reset row: its observation and flags, from the state reset() left.
            stats["resets"] += 1
            task.set_state(env, row["state"], 0)
            problems = []
            ulps = obs_ulps(env._get_obs(), row["obs"])
            if ulps == 2:
                problems.append("reset observation %s != %s" % (env._get_obs(), row["obs"]))
            stats["obs_1ulp"] += ulps == 1
            if row["terminated"] or row["truncated"]:
                problems.append("reset row has a flag set")
            if problems:
                fail(row, "; ".join(problems))
            prev = row
            continue

        if prev is None or prev["episode"] != row["episode"] or prev["t"] != t - 1:
            fail(row, "row does not follow its episode's previous row")
            prev = row
            continue

        stats["steps"] += 1
        task.set_state(env, prev["state"], t - 1)
        wrapped._elapsed_steps = t - 1
        obs, reward, terminated, truncated, _ = wrapped.step(task.parse_action(row["action"]))

        problems = []
        new_state = [float(v) for v in env.state]
        for i, (a, b) in enumerate(zip(new_state, row["state"])):
            d = a - b
            if i in task.angles:
                d = math.remainder(d, two_pi)
            d = abs(d)
            scaled = d / max(1.0, abs(b))
            stats["state_dev"] = max(stats["state_dev"], d)
            stats["state_scaled"] = max(stats["state_scaled"], scaled)
            if not scaled <= task.state_tol:
                problems.append("state_%d %r vs %r" % (i, a, b))

        reward = float(reward)
        rdev = abs(reward - row["reward"])
        stats["reward_dev"] = max(stats["reward_dev"], rdev)
        if task.reward_tol is None:
            ok = reward == row["reward"]
        else:
            ok = rdev <= task.reward_tol * max(1.0, abs(row["reward"]))
        if not ok:
            problems.append("reward %r vs %r" % (reward, row["reward"]))

        if bool(terminated) != row["terminated"]:
            problems.append("terminated %s vs %s" % (bool(terminated), row["terminated"]))
        if bool(truncated) != row["truncated"]:
            problems.append("truncated %s vs %s" % (bool(truncated), row["truncated"]))

        ulps = obs_ulps(obs, row["obs"])
        if ulps == 2:
            problems.append("observation %s vs %s" % (obs, row["obs"]))
        stats["obs_1ulp"] += ulps == 1

        if problems:
            fail(row, "; ".join(problems))
        prev = row

    # Episodes must end at their first flagged row.
    last = {}
    for row in rows:
        last[row["episode"]] = row
    for row in rows:
        if row["t"] > 0 and (row["terminated"] or row["truncated"]) and last[row["episode"]] is not row:
            fail(row, "episode continues past a terminated or truncated row")

    stats["rows"] = len(rows)
    stats["draws"] = check_reset_draws(task, rows, fail)
    return stats, messages


def check_reset_draws(task, rows, fail):
    """Regenerates the random episodes' initial states (through reset()) and actions from the
    file's seed: one generator, per episode the reset draw, then one action per step. Returns
    how many episodes were checked."""
    rng = np.random.default_rng(task.ref_seed)
    env = task.make(rng)
    episodes = {}
    for row in rows:
        episodes.setdefault(row["episode"], []).append(row)
    checked = 0
    for ep in sorted(episodes)[:REF_RANDOM_EPISODES]:
        ep_rows = episodes[ep]
        env.reset()
        if [float(v) for v in env.state] != ep_rows[0]["state"]:
            fail(ep_rows[0], "reset() draw %s != recorded initial state" % (env.state,))
            return checked
        for row in ep_rows[1:]:
            if task.n_actions is None:
                action = float(np.float32(rng.uniform(-2.5, 2.5)))
                recorded = float(row["action"])
            else:
                action = int(rng.integers(0, task.n_actions))
                recorded = int(row["action"])
            if action != recorded:
                fail(row, "drawn action %r != recorded %r" % (action, recorded))
                return checked
        checked += 1
    return checked


def run_check(directory, tasks):
    print("checking against %s: Python %s, NumPy %s"
          % (directory, platform.python_version(), np.__version__))
    header = ("task", "rows", "resets", "steps", "max state dev", "(scaled)",
              "max reward dev", "obs 1 ulp", "reset draws", "failures")
    table = []
    all_messages = []
    total_failures = 0
    for task in tasks:
        path = os.path.join(directory, task.env_id + ".csv")
        if not os.path.isfile(path):
            print("%s: missing %s" % (task.env_id, path), file=sys.stderr)
            total_failures += 1
            continue
        stats, messages = check_task(task, path)
        total_failures += stats["failures"]
        all_messages += ["%s %s" % (task.env_id, m) for m in messages]
        table.append((task.env_id, str(stats["rows"]), str(stats["resets"]), str(stats["steps"]),
                      "%.2g" % stats["state_dev"], "%.2g" % stats["state_scaled"],
                      "%.2g" % stats["reward_dev"], str(stats["obs_1ulp"]),
                      "%d episodes" % stats["draws"], str(stats["failures"])))
    print_table(header, table)
    for m in all_messages:
        print("  " + m)
    print("PASS" if total_failures == 0 else "FAIL: %d failing rows" % total_failures)
    return 0 if total_failures == 0 else 1


# ---------------------------------------------------------------------------------------------
# Rate mode
# ---------------------------------------------------------------------------------------------


def run_rate(task, steps, seed):
    """Steps a uniform-random policy for `steps` steps; returns the loop's seconds."""
    rng = np.random.default_rng(seed)  # the policy's and the resets' draws
    env = TimeLimit(task.make(rng), task.max_steps)
    sample = task.sample
    env.reset()
    start = time.perf_counter()
    for _ in range(steps):
        action = sample(rng)
        observation, reward, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            observation, info = env.reset()
    return time.perf_counter() - start


def print_table(header, rows):
    widths = [max(len(r[i]) for r in [header] + rows) for i in range(len(header))]
    for r in [header] + rows:
        cells = [r[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(r[1:], widths[1:])]
        print("  ".join(cells))


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Gymnasium's classic-control tasks in NumPy: steps per second of a "
        "uniform-random policy, or (--check) a step-by-step replay of the reference "
        "trajectories.")
    parser.add_argument("--check", metavar="DIR",
                        help="replay the reference CSV files in DIR (the reference "
                        "trajectories' folder) and exit 1 if any row is outside tolerance")
    parser.add_argument("--steps", type=int, default=1_000_000,
                        help="steps per task in rate mode (default 1000000)")
    parser.add_argument("--seed", type=int, default=1, help="seed of the random policy (default 1)")
    parser.add_argument("--tasks", default=",".join(t.name for t in TASKS),
                        help="comma-separated tasks among %s (default all)"
                        % ", ".join(t.name for t in TASKS))
    args = parser.parse_args(argv)

    names = [n.strip() for n in args.tasks.split(",") if n.strip()]
    unknown = [n for n in names if n not in TASK_BY_NAME]
    if unknown or not names:
        parser.error("unknown task(s) %s; choose among %s"
                     % (", ".join(unknown) or "(none given)", ", ".join(TASK_BY_NAME)))
    tasks = [TASK_BY_NAME[n] for n in names]

    if args.check is not None:
        return run_check(args.check, tasks)

    if args.steps <= 0:
        parser.error("--steps must be positive")
    print("Python %s, NumPy %s: uniform-random policy, seed %d"
          % (platform.python_version(), np.__version__, args.seed))
    # Fixed widths, so that each task's line is printed as soon as it is measured.
    name_w = max(len("task"), max(len(t.name) for t in tasks))
    steps_w = max(len("steps"), len(str(args.steps)))
    line = "%-*s  %*s  %9s  %10s"
    print(line % (name_w, "task", steps_w, "steps", "seconds", "steps/s"), flush=True)
    for task in tasks:
        seconds = run_rate(task, args.steps, args.seed)
        print(line % (name_w, task.name, steps_w, args.steps, "%.3f" % seconds,
                      "%.0f" % (args.steps / seconds)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
