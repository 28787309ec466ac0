"""The figures of one input that is not a grid: p_sa per attack (bars) or against a swept axis
(lines), the final consensus per config, and the curves over training of each config's first
seed (honest returns, consensus, ComA-FedRL's communication intervals)."""
import math

import matplotlib.pyplot as plt
import numpy as np

from .formats import attack_name, series_label, short_key, slug
from .inputs import consensus_curve, fnum, honest_return_curve, interval_curves

MA_WINDOW = 60


def bars_by_attack(rep, inp, configs, strategy, tag):
    """p_sa per attack, one bar per remaining label (e.g. lambda), error bars = ci95 over seeds."""
    attacks = list(dict.fromkeys(attack_name(c) for c in configs))
    drop = ["adversary.attack", "federation.strategy"]
    hue = []  # per config: its bar within its attack's group
    for c in configs:
        h = series_label(c, drop) if inp.keys else c.label
        if h == c.label and inp.keys and set(inp.keys) <= set(drop):
            h = ""
        hue.append(h)
    hues = list(dict.fromkeys(hue))
    fig, ax = plt.subplots(figsize=(max(5.0, 1.4 * len(attacks) * max(1, len(hues)) ** 0.5 + 2),
                                    3.8))
    width = 0.8 / max(1, len(hues))
    for j, h in enumerate(hues):
        xs, ys, es = [], [], []
        for c, ch in zip(configs, hue):
            if ch == h and c.mean("p_sa") is not None:
                xs.append(attacks.index(attack_name(c)) + (j - (len(hues) - 1) / 2) * width)
                ys.append(100 * c.mean("p_sa"))
                es.append(100 * (c.ci95("p_sa") or 0.0))
        ax.bar(xs, ys, width, yerr=es, capsize=3, label=h or None)
    ax.set_xticks(range(len(attacks)), attacks)
    ax.set_ylabel("p_sa (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"{strategy}: attack success p_sa per attack ({inp.name})")
    if any(hues):
        ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    seeds = sorted({c.seeds for c in configs})
    rep.save(fig, f"psa-{tag}", f"{strategy}: p_sa per attack from {inp.name}; error bars are "
             f"the 95% confidence intervals of the mean (Student t) over "
             f"{'/'.join(map(str, seeds))} seed(s).")


def line_plot(rep, inp, key):
    """p_sa and consensus std against key; returns the series drawn: label -> configs in the
    order of key's values."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    series = {}
    for c in inp.configs:
        series.setdefault(series_label(c, [key]), []).append(c)
    for cs in series.values():
        cs.sort(key=lambda c: fnum(c.swept[key]))
    for name, cs in series.items():
        x = [fnum(c.swept[key]) for c in cs]
        for ax, m, scale in ((axes[0], "p_sa", 100), (axes[1], "consensus_std", 1)):
            y = [None if c.mean(m) is None else scale * c.mean(m) for c in cs]
            e = [scale * (c.ci95(m) or 0.0) for c in cs]
            ax.errorbar(x, [np.nan if v is None else v for v in y], yerr=e, marker="o",
                        capsize=3, label=name)
    axes[0].set_ylabel("p_sa (%)")
    axes[1].set_ylabel("std of the consensus parameters")
    for ax in axes:
        ax.set_xlabel(key)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"p_sa against {short_key(key)} ({inp.name})")
    axes[1].set_title(f"consensus std against {short_key(key)}")
    rep.save(fig, f"line-{slug(inp.name)}", f"p_sa and consensus std against {key} from "
             f"{inp.name}, one line per series; error bars are the 95% confidence intervals of "
             f"the mean (Student t) over seeds.")
    return series


def consensus_bars(rep, inp):
    cs = inp.configs
    fig, axes = plt.subplots(1, 3, figsize=(max(11, 0.8 * len(cs) + 5), 4.4))
    x = np.arange(len(cs))
    for ax, m, title in ((axes[0], "consensus_norm", "norm"), (axes[1], "consensus_std", "std"),
                         (axes[2], "policy_disagreement", "policy disagreement")):
        raw = [c.mean(m) for c in cs]
        ok = [v is not None and math.isfinite(v) for v in raw]
        y = [v if k else 0.0 for v, k in zip(raw, ok)]
        e = [(c.ci95(m) or 0.0) if k else 0.0 for c, k in zip(cs, ok)]
        ax.bar(x, y, yerr=e, capsize=3, color="tab:gray")
        pos = [v for v in y if v > 0]
        if pos and max(pos) / min(pos) > 1e3:
            ax.set_yscale("log")  # diverged configs would flatten the others to nothing
        for xi, k in zip(x, ok):
            if not k:  # no finite value: the parameters overflowed in some seed
                ax.annotate("n/a", (xi, 0), xycoords=("data", "axes fraction"), ha="center",
                            xytext=(0, 4), textcoords="offset points", fontsize=8, color="red")
        ax.set_xticks(x, [c.label for c in cs], rotation=45, ha="right", fontsize=7)
        if m == "policy_disagreement":
            ax.set_ylabel("mean TV distance, honest pairs, visited states")
            ax.set_title("policy disagreement per config")
        else:
            ax.set_ylabel(f"final consensus parameter {title}")
            ax.set_title(f"consensus {title} per config")
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"Final consensus parameters ({inp.name})")
    rep.save(fig, f"consensus-{slug(inp.name)}", f"Final consensus parameter norm and std per "
             f"config from {inp.name} (the paper's figures: over all table entries, unvisited "
             f"states and the row offsets softmax ignores included), and beside them the policy "
             f"disagreement: the mean total-variation distance between the honest agents' final "
             f"policies over the states they trained on (0: they act alike); error bars are the "
             f"95% confidence intervals of the mean (Student t) over seeds; n/a: no finite value "
             f"(or, for the disagreement, not a tabular policy).")


def moving_average(x, w):
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return x
    w = min(w, len(x))
    c = np.cumsum(np.insert(x, 0, 0.0))
    out = np.empty(len(x))
    for i in range(len(x)):  # trailing window, shorter at the start
        lo = max(0, i + 1 - w)
        out[i] = (c[i + 1] - c[lo]) / (i + 1 - lo)
    return out


def return_curves(rep, inp):
    fig, ax = plt.subplots(figsize=(8, 4))
    for c in inp.configs:
        ep, r = honest_return_curve(c.run_dirs[0], c.summary)
        if len(ep):
            ax.plot(ep, moving_average(r, MA_WINDOW), lw=1.2, label=c.label)
    ax.set_xlabel("episode")
    ax.set_ylabel(f"return, honest mean, moving average {MA_WINDOW}")
    ax.set_title(f"Cumulative return per episode, honest agents ({inp.name})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if len(inp.configs) > 6 else 1)
    rep.save(fig, f"return-{slug(inp.name)}", f"Return (cumulative reward of the episode) "
             f"averaged over honest agents, trailing moving average of {MA_WINDOW} episodes, "
             f"from the first seed of each config in {inp.name}.")


def consensus_curves(rep, inp):
    """Paper Figs. theta_norm_adam_lr and vary_lr_theta_std: the honest agents' mean parameters
    (norm and element std) at every round close, from consensus.csv of each config's first seed."""
    series = []
    for c in inp.configs:
        curve = consensus_curve(c.run_dirs[0])
        if curve is not None:
            series.append((c, *curve))
    if not series:
        return
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.2))
    colors = plt.cm.tab20(np.linspace(0, 1, max(2, len(series))))
    for idx, (c, rnd, norm, std) in enumerate(series):
        ok = np.isfinite(norm) & np.isfinite(std)
        style = ["-", "--", ":", "-."][idx // 20 % 4]
        axes[0].plot(rnd[ok], norm[ok], lw=1.1, ls=style, color=colors[idx], label=c.label)
        axes[1].plot(rnd[ok], std[ok], lw=1.1, ls=style, color=colors[idx], label=c.label)
    for ax, what in zip(axes, ["norm", "standard deviation"]):
        ax.set_xlabel("round (episode)")
        ax.set_ylabel(f"consensus parameters: {what}")
        ax.set_yscale("symlog", linthresh=1e-2)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    fig.suptitle(f"Consensus of the honest agents over training ({inp.name})")
    fig.tight_layout()  # and again in rep.save: one pass lays out the outside legend otherwise
    rep.save(fig, f"consensus-curves-{slug(inp.name)}", f"Norm and element standard deviation of "
             f"the honest agents' mean parameters at every round close, first seed of each config "
             f"in {inp.name} (paper Figs. theta_norm_adam_lr and vary_lr_theta_std); overflowed "
             f"(non-finite) values are left out; symmetric log scale.")


def interval_plot(rep, inp):
    coma = [c for c in inp.configs if c.info["strategy"] == "coma"]
    curves = [(c, interval_curves(c.run_dirs[0], c.summary)) for c in coma]
    curves = [(c, k) for c, k in curves if k is not None]
    if not curves:
        return
    fig, ax = plt.subplots(figsize=(8, 4))
    for i, (c, (ep, adv, hon)) in enumerate(curves):
        col = f"C{i % 10}"
        if adv is not None:
            ax.plot(ep, adv, color=col, ls="--", lw=1.2, label=f"{c.label}: adversarial")
        if hon is not None:
            ax.plot(ep, hon, color=col, ls="-", lw=1.2, label=f"{c.label}: honest")
    ax.set_xlabel("episode")
    ax.set_ylabel("communication interval (episodes)")
    ax.set_title(f"ComA-FedRL mean communication interval ({inp.name})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    rep.save(fig, f"intervals-{slug(inp.name)}", f"Mean communication interval per episode of "
             f"the adversarial (dashed) and honest (solid) agents, first seed of each ComA "
             f"config in {inp.name}.")
