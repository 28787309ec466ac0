"""Learning curves of runs on the control tasks (and of any run with a curve.csv): the honest
agents' mean greedy return against trajectories per agent and against simulated seconds, the mean
over seeds with a 90% band (the 5th to the 95th percentile over seeds at each point), one figure
per input; and a table of final returns, p_sa and trajectories to the target return."""
import os

import matplotlib.pyplot as plt
import numpy as np

from .formats import num, slug
from .inputs import honest_ids, read_csv

CONTROL_TASKS = ("cartpole", "acrobot", "mountain_car", "pendulum")


def has_curves(inp):
    return any(os.path.exists(os.path.join(d, "curve.csv")) for c in inp.configs
               for d in c.run_dirs)


def seed_curve(run_dir, summary):
    """(rounds, trajectories, seconds, return) arrays of one run: at each curve round, the means
    over its honest agents (the gradient strategies: the server's policy, agent -1); None without
    a curve.csv."""
    path = os.path.join(run_dir, "curve.csv")
    if not os.path.exists(path):
        return None
    hon = set(honest_ids(summary)) | {-1}  # -1: the server's policy (fedpg, fedpg_br)
    by = {}
    for r in read_csv(path):
        if int(r["agent"]) in hon:
            by.setdefault(int(r["round"]), []).append(
                (float(r["trajectories"]), float(r["sim_time"]), float(r["eval_return"])))
    rounds = sorted(by)
    mean = lambda k, j: float(np.mean([p[j] for p in by[k]]))
    return (np.array(rounds), np.array([mean(k, 0) for k in rounds]),
            np.array([mean(k, 1) for k in rounds]), np.array([mean(k, 2) for k in rounds]))


def config_curves(c):
    """A config's seeds' curves on the rounds all of them share: (trajectories, seconds) means
    over seeds and the (seeds x rounds) returns."""
    curves = [seed_curve(d, c.summary) for d in c.run_dirs]
    curves = [x for x in curves if x is not None and len(x[0])]
    if not curves:
        return None
    common = sorted(set.intersection(*(set(x[0].tolist()) for x in curves)))
    if not common:
        return None
    pick = lambda x, j: np.array([x[j][list(x[0]).index(k)] for k in common])
    traj = np.mean([pick(x, 1) for x in curves], axis=0)
    secs = np.mean([pick(x, 2) for x in curves], axis=0)
    rets = np.array([pick(x, 3) for x in curves])
    return traj, secs, rets


def attack_of(c):
    """The attack a config's adversaries run ("a, b" for several), or None without adversaries."""
    adv = c.summary.get("config", {}).get("adversary", {})
    if not adv.get("agents"):
        return None
    attacks = adv.get("attack", [])
    attacks = attacks if isinstance(attacks, list) else [attacks]
    return ", ".join(sorted(set(str(a) for a in attacks)))


def curves_figure(rep, inp, series, target, what):
    """One figure: each config's mean curve and 90% band against trajectories and seconds."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.3), sharey=True)
    colors = plt.cm.tab10(np.linspace(0, 1, 10))
    for idx, (c, (traj, secs, rets)) in enumerate(series):
        col = colors[idx % 10]
        mean = rets.mean(axis=0)
        lo, hi = np.percentile(rets, 5, axis=0), np.percentile(rets, 95, axis=0)
        for ax, x in zip(axes, (traj, secs)):
            ax.plot(x, mean, lw=1.3, color=col, label=f"{c.label} ({len(rets)} seeds)")
            ax.fill_between(x, lo, hi, color=col, alpha=0.15, lw=0)
    for ax, xlabel in zip(axes, ("trajectories per agent", "simulated time (s)")):
        ax.set_xlabel(xlabel)
        ax.axhline(target, color="grey", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("greedy return, honest mean")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    title = inp.name if what is None else f"{inp.name}, {what}"
    fig.suptitle(f"Learning curves ({title})")
    fig.tight_layout()
    rep.save(fig, f"curves-{slug(title)}",
             f"The honest agents' mean greedy return (run.curve_episodes episodes at each point; "
             f"under fedpg and fedpg_br the server's policy) against trajectories per agent (left) "
             f"and simulated seconds (right), {title}: the mean over seeds and the 90% band (5th "
             f"to 95th percentile over seeds); the dotted line is the target return "
             f"{num(target, '%g')}.")


def curves_section(rep, inp, target):
    series = [(c, config_curves(c)) for c in inp.configs]
    series = [(c, s) for c, s in series if s is not None]
    if not series:
        return
    # One figure per attack when the configs run several and some attack has several configs
    # (the rules compared under it; the configs without adversaries in their own), else one.
    groups = {}
    for c, s in series:
        groups.setdefault(attack_of(c), []).append((c, s))
    if len(groups) == 1 or max(len(g) for g in groups.values()) == 1:
        curves_figure(rep, inp, series, target, None)
    else:
        for attack, members in groups.items():
            curves_figure(rep, inp, members, target,
                          "no attack" if attack is None else f"attack {attack}")
    rows = []
    for c, (traj, secs, rets) in series:
        at = [reached_target(d, c.summary, target) for d in c.run_dirs]
        at = [a for a in at if a is not None]
        rows.append([c.label, len(rets), c.pm("eval_return", 1, "%.1f"),
                     c.pm("baseline_eval_return", 1, "%.1f") if c.mean("baseline_eval_return")
                     is not None else "n/a", c.pm("p_sa", 100, "%.1f", "%"),
                     f"{len(at)} of {len(c.run_dirs)}",
                     num(float(np.median([a[0] for a in at])), "%.0f") if at else "n/a",
                     num(float(np.median([a[1] for a in at])), "%.1f") if at else "n/a"])
    rep.table(["config", "seeds", "final greedy return", "honest twin's", "p_sa",
               f"reached {num(target, '%g')}", "trajectories to it (median)",
               "seconds to it (median)"], rows)


def reached_target(run_dir, summary, target):
    """(trajectories per agent, simulated seconds) at the first curve point whose honest mean
    greedy return reaches the target, or None."""
    curve = seed_curve(run_dir, summary)
    if curve is None:
        return None
    for traj, secs, ret in zip(curve[1], curve[2], curve[3]):
        if ret >= target:
            return float(traj), float(secs)
    return None
