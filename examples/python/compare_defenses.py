"""Compare two defenses over seeds and plot: the paper's GridWorld FedRL job under AdAMInG, with
the paper's mean and with the coordinate-wise median, seeds 1-5; p_sa per seed and its mean with
a 95% interval, and a figure.

    PYTHONPATH=build/python python3 examples/python/compare_defenses.py [OUT.png]
"""

import os
import statistics
import sys

import fedrl

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SCENARIO = os.path.join(ROOT, "scenarios", "paper", "gridworld-adaming.toml")
T95 = {5: 2.776}  # Student's t, 4 degrees of freedom


def p_sa(aggregator, seed):
    s = fedrl.load(SCENARIO, {"defense.aggregator": aggregator, "defense.f": 1})
    return fedrl.run(s, seed=seed).summary["p_sa"]


def main(out):
    seeds = [1, 2, 3, 4, 5]
    rows = {}
    for rule in ("mean", "median"):
        v = [100 * p_sa(rule, seed) for seed in seeds]
        half = T95[len(v)] * statistics.stdev(v) / len(v) ** 0.5
        rows[rule] = v
        print(f"{rule:>7}: p_sa {statistics.mean(v):6.2f}% +- {half:5.2f} "
              f"(seeds {seeds[0]}-{seeds[-1]}: {', '.join(f'{x:.1f}' for x in v)})")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5, 3.2))
    for k, (rule, v) in enumerate(rows.items()):
        ax.scatter([k] * len(v), v, label=rule)
        ax.hlines(statistics.mean(v), k - 0.2, k + 0.2, color="black")
    ax.set_xticks(range(len(rows)), list(rows))
    ax.set_ylabel("p_sa (%)")
    ax.set_title("AdAMInG (agent 0 of 12), paper GridWorld FedRL")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"figure: {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else os.path.join("runs", "python", "compare_defenses.png"))
