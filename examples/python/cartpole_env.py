"""Bring your own environment: CartPole-v1 written in Python with Gymnasium's API, federated by
fedrl beside its C++ CartPole, and the steps per second of each.

    PYTHONPATH=build/python python3 examples/python/cartpole_env.py

The equations are those of fedrl's C++ port (envs/classic_control/cartpole.cpp, in Gymnasium's
operation order), and the start state is drawn from fedrl's stream for the agent
(options["fedrl_rng"]) as the C++ task draws it: the two runs are the same run, bit for bit.
"""

import math
import os
import sys
import time

import numpy as np

import fedrl


@fedrl.environment("py_cartpole", max_steps=500, worst_return=0.0)
class CartPole:
    """CartPole-v1 in Python (Gymnasium's equations)"""

    gravity, masscart, masspole, length, force_mag, tau = 9.8, 1.0, 0.1, 0.5, 10.0, 0.02
    theta_threshold = 12 * 2 * math.pi / 360
    x_threshold = 2.4

    def __init__(self):
        self.total_mass = self.masspole + self.masscart
        self.polemass_length = self.masspole * self.length
        self.action_space = fedrl.Discrete(2)
        self.observation_space = fedrl.Box(-np.inf, np.inf, shape=(4,))
        self.state = None

    def reset(self, seed=None, options=None):
        rng = (options or {}).get("fedrl_rng")
        if rng is not None:  # fedrl's draws, in the C++ task's order
            self.state = [rng.uniform(-0.05, 0.05) for _ in range(4)]
        else:
            self.state = list(np.random.default_rng(seed).uniform(-0.05, 0.05, 4))
        return np.array(self.state, dtype=np.float32), {}

    def step(self, action):
        x, x_dot, theta, theta_dot = self.state
        force = self.force_mag if action == 1 else -self.force_mag
        costheta, sintheta = math.cos(theta), math.sin(theta)
        temp = (force + self.polemass_length * (theta_dot * theta_dot) * sintheta) / self.total_mass
        thetaacc = (self.gravity * sintheta - costheta * temp) / (
            self.length * (4.0 / 3.0 - self.masspole * (costheta * costheta) / self.total_mass))
        xacc = temp - self.polemass_length * thetaacc * costheta / self.total_mass
        x, x_dot = x + self.tau * x_dot, x_dot + self.tau * xacc
        theta, theta_dot = theta + self.tau * theta_dot, theta_dot + self.tau * thetaacc
        self.state = [x, x_dot, theta, theta_dot]
        terminated = (x < -self.x_threshold or x > self.x_threshold
                      or theta < -self.theta_threshold or theta > self.theta_threshold)
        return np.array(self.state, dtype=np.float32), 1.0, terminated, False, {}


def steps_per_second(kind, scenario):
    s = fedrl.load(scenario, {"env.kind": kind, "run.baseline": False})
    t = time.perf_counter()
    r = fedrl.run(s, jobs=1)
    wall = time.perf_counter() - t
    return r, r.episodes["steps"].sum() / wall


if __name__ == "__main__":
    root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
    scenario = os.path.join(root, "scenarios", "control", "cartpole-lone.toml")
    c, c_rate = steps_per_second("cartpole", scenario)
    p, p_rate = steps_per_second("py_cartpole", scenario)
    same = np.array_equal(c.episodes["return"], p.episodes["return"])
    print(f"C++ CartPole:    {c_rate:12,.0f} steps/s (whole run: episodes, learning, messages)")
    print(f"Python CartPole: {p_rate:12,.0f} steps/s")
    print(f"same returns in all {len(c.episodes['return'])} episodes: {same}; "
          f"same final parameters: {c.params_fingerprint == p.params_fingerprint}")
    sys.exit(0 if same else 1)
