"""Write a new detector in Python: a CUSUM of each update's distance to the coordinate-wise
median of the round, over the median distance (the score of fedrl's C++ `cusum`, SPEC 11), run
on the paper's GridWorld job under AdAMInG beside the C++ detector, seeds 1-3.

    PYTHONPATH=build/python python3 examples/python/new_detector.py
"""

import os

import numpy as np

import fedrl

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SCENARIO = os.path.join(ROOT, "scenarios", "paper", "gridworld-coma-adaming.toml")


@fedrl.detector("py_median_cusum")
class MedianCusum:
    """CUSUM of ||theta_j - M|| / median_k ||theta_k - M|| (kappa 4, h 10), M the median"""

    kappa, h = 4.0, 10.0

    def __init__(self, n_agents, seed):
        self.s = np.zeros(n_agents)

    def see_updates(self, thetas, agents, fresh):
        m = np.median(thetas, axis=0)
        dist = np.linalg.norm(thetas - m, axis=1)
        med = np.median(dist)
        if not np.isfinite(med) or med == 0:
            return []
        decided = []
        for a, d in zip(agents, dist):
            if a in fresh:
                x = d / med if np.isfinite(d) else np.inf
                self.s[a] = max(0.0, self.s[a] + x - self.kappa)
                decided.append(int(a))
        return decided

    def flagged(self, agent):
        return bool(self.s[agent] > self.h)

    def statistic(self, agent):
        return float(self.s[agent])


def detection(detector, seed):
    s = fedrl.load(SCENARIO, {"defense.detector": detector, "federation.strategy": "fedrl",
                              "defense.cusum_kappa": 4.0, "defense.cusum_h": 10.0,
                              "learner.lr": 0.2})
    d = fedrl.run(s, seed=seed).summary["detection"]
    adv = d["adversaries"][0]
    honest = d["honest"]
    alarms = sum(h["episodes_flagged"] for h in honest) / sum(h["episodes"] for h in honest)
    return adv.get("latency_episodes"), alarms


if __name__ == "__main__":
    agree = True
    for seed in (1, 2, 3):
        got = {}
        for det in ("cusum", "py_median_cusum"):
            got[det] = detection(det, seed)
            lat, alarms = got[det]
            print(f"seed {seed} {det:>16}: latency {lat} honest episodes, "
                  f"false alarms {100 * alarms:.2f}% of honest agent-episodes")
        agree &= got["cusum"] == got["py_median_cusum"]
    print(f"the Python detector decides as the C++ cusum on every seed: {agree}")
    raise SystemExit(0 if agree else 1)
