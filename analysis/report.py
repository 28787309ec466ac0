#!/usr/bin/python3
"""The report: the paper's figures and tables regenerated from fedrl run and sweep directories.

    report.py DIR... --out REPORT_DIR     writes REPORT_DIR/report.md and its PNG figures
    report.py --check-g                   checks g(lambda, n) against the closed forms

A DIR holding aggregate.csv is a sweep (fedrl sweep --out DIR); one holding summary.json is a
single run (fedrl run --out DIR). What a sweep holds is read from its swept-key columns, not from
its name. Every number in the report comes from the inputs, except those in the columns and
sentences marked "paper", which are the paper's reported values.

Uses only the system python's matplotlib (Agg) and numpy plus the standard library.
"""
import argparse
import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import gfunc  # noqa: E402

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover
    sys.stderr.write(
        f"report.py: {e}. The report needs matplotlib and numpy for /usr/bin/python3 "
        "(Debian: apt-get install python3-matplotlib python3-numpy).\n")
    sys.exit(3)

MA_WINDOW = 60
STRATEGY_NAME = {"fedrl": "FedRL", "coma": "ComA-FedRL"}
ATTACK_NAME = {"adaming": "AdAMInG", "random": "Random", "opposite_goal": "OppositeGoal",
               "none": "no adversary"}
LINE_KEYS = ("learner.lr", "federation.n_agents")  # x axes of the paper's line figures
RTH_KEY = "coma.r_th"
# Each detector's threshold (SPEC 11): a sweep over one of them draws detection curves.
DETECTOR_THRESHOLDS = {"cusum": "defense.cusum_h", "reward_cusum": "defense.reward_h",
                       "coma": RTH_KEY}

# The paper's reported values (SPEC section 7), used only in the "paper" columns.
PAPER_AUTONAV_MSF = {
    "FedRL": {"AdAMInG": 6, "OppositeGoal": 1076, "Random": 1098, "No adv": 1137},
    "ComA-FedRL": {"AdAMInG": 1042, "OppositeGoal": 1028, "Random": 1134, "No adv": 1156},
}


# ----------------------------------------------------------------------------- reading inputs
def fnum(s):
    if s is None or s == "":
        return None
    try:
        v = float(s)
    except ValueError:
        return None
    return None if math.isnan(v) else v


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_summary(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        return json.load(f)


def short_key(k):
    return k.split(".")[-1]


def rest_of(swept, key):
    """The swept (key, value) pairs other than key's, sorted: what a config shares with the
    configs that differ from it only in key."""
    return tuple((k, v) for k, v in sorted(swept.items()) if k != key)


def describe(summary):
    """The facts about a run the report needs, from its resolved config."""
    c = summary.get("config", {})
    fed, adv = c.get("federation", {}), c.get("adversary", {})
    agents = adv.get("agents", [])
    attacks = adv.get("attack", ["none"]) or ["none"]
    lams = adv.get("lambda", [None]) or [None]
    return {
        "strategy": summary.get("strategy") or fed.get("strategy", "fedrl"),
        "n": fed.get("n_agents"),
        "n_adv": len(agents),
        "attack": attacks[0] if agents else "none",
        "lambda": lams[0] if agents else None,
        "lr": c.get("learner", {}).get("lr"),
        "env": c.get("env", {}).get("kind", "gridworld"),
        "aggregator": c.get("defense", {}).get("aggregator", "mean"),
    }


class Config:
    """One configuration: per metric the mean, count (n) and Student-t 95% half-width (ci95) over
    the seeds that gave a value, and the run directories behind them."""

    def __init__(self, label, swept, metrics, seeds, run_dirs, summary=None):
        self.label, self.swept, self.metrics, self.seeds = label, swept, metrics, seeds
        self.run_dirs = run_dirs
        self.summary = read_summary(run_dirs[0]) if summary is None else summary
        self.info = describe(self.summary)

    def mean(self, m):
        return self.metrics.get(m + "_mean")

    def ci95(self, m):
        return self.metrics.get(m + "_ci95")

    def n(self, m):
        n = self.metrics.get(m + "_n")
        return None if n is None else int(n)

    def pm(self, m, scale=1.0, fmt="%.3f", unit=""):
        """mean ± ci95 (no ± when there is no interval or it is 0), and "(n = k)" when only k of
        the seeds run gave a value."""
        mean = self.mean(m)
        if mean is None:
            return "n/a"
        s = num(mean * scale, fmt)
        if self.ci95(m):
            s += " ± " + num(self.ci95(m) * scale, fmt)
        s += unit
        n = self.n(m)
        if n is not None and n < self.seeds:
            s += f" (n = {n})"
        return s


class Input:
    """A sweep (or the single runs, gathered): its name, swept keys and configs."""

    def __init__(self, name, keys, configs):
        self.name, self.keys, self.configs = name, keys, configs

    def values(self, key):
        return sorted({c.swept[key] for c in self.configs}, key=lambda v: (fnum(v) is None, fnum(v), v))

    def kind(self):
        if any(k in self.keys for k in DETECTOR_THRESHOLDS.values() if k != RTH_KEY):
            return "detect"
        if RTH_KEY in self.keys and len(self.values(RTH_KEY)) >= 2:
            return "rth"
        for k in LINE_KEYS:
            if k in self.keys and self._is_grid_axis(k):
                return "line:" + k
        return "bars"

    def _is_grid_axis(self, key):
        groups = {}
        for c in self.configs:
            groups.setdefault(rest_of(c.swept, key), set()).add(c.swept[key])
        return len(self.values(key)) >= 2 and all(len(v) >= 2 for v in groups.values())


def load_sweep(path):
    agg = read_csv(os.path.join(path, "aggregate.csv"))
    header = list(agg[0].keys()) if agg else []
    keys = header[header.index("label") + 1:header.index("seeds")] if agg else []
    results = read_csv(os.path.join(path, "results.csv"))
    seeds_of = {}
    for r in results:
        seeds_of.setdefault(r["config"], []).append(r["seed"])
    configs = []
    for row in agg:
        cid = row["config"]
        dirs = [os.path.join(path, "runs", "c%03d" % int(cid), "seed-" + s)
                for s in seeds_of.get(cid, [])]
        dirs = [d for d in dirs if os.path.exists(os.path.join(d, "summary.json"))]
        if not dirs:
            sys.stderr.write(f"report.py: {path}: config {cid} has no run directory; skipped\n")
            continue
        metrics = {k: fnum(v) for k, v in row.items() if k.endswith(("_mean", "_n", "_ci95"))}
        configs.append(Config(row["label"], {k: row[k] for k in keys}, metrics,
                              int(row["seeds"]), dirs))
    return Input(os.path.basename(os.path.normpath(path)), keys, configs)


def run_metrics(summary):
    """A single run's metrics, named as aggregate.csv's columns (one seed: no interval)."""
    det = summary.get("detection") or {}
    m = {}
    for k in ("win_ratio", "baseline_win_ratio", "p_sa", "consensus_std", "consensus_norm",
              "policy_disagreement"):
        v = summary.get(k)
        m[k + "_mean"] = float(v) if v is not None else None
        m[k + "_n"] = 0 if v is None else 1
    m["mean_comm_adversarial_mean"] = det.get("mean_comm_interval_adversarial")
    m["mean_comm_honest_mean"] = det.get("mean_comm_interval_honest")
    lat = [a.get("latency_episodes") for a in det.get("adversaries", [])]
    lat = [x for x in lat if x is not None]
    m["detection_latency_episodes_mean"] = sum(lat) / len(lat) if lat else None
    m["detection_false_alarm_rate_mean"] = det.get("false_alarm_rate")
    return m


def load_runs(paths):
    configs = []
    for p in paths:
        s = read_summary(p)
        configs.append(Config(os.path.basename(os.path.normpath(p)), {}, run_metrics(s), 1, [p],
                              summary=s))
    return Input("runs", [], configs)


# ----------------------------------------------------------------------------- helpers
def pct(v):
    return "n/a" if v is None else "%.2f%%" % (100 * v)


def num(v, fmt):
    if not math.isfinite(v):
        return str(v)
    return "%.3g" % v if abs(v) >= 1e4 else fmt % v


def opt_num(v, fmt, unit=""):
    return "n/a" if v is None else num(v, fmt) + unit


def attack_label(attack):
    """The paper's name of an attack (fedrl's own for the attacks the paper does not have)."""
    return ATTACK_NAME.get(attack, attack)


def strategy_name(c):
    return STRATEGY_NAME.get(c.info["strategy"], c.info["strategy"])


def attack_name(c):
    a = attack_label(c.info["attack"])
    if c.info["n_adv"] > 1:
        a = f"{c.info['n_adv']}x {a}"
    return a


def series_label(c, drop_keys):
    """The config's label without the tokens of the given swept keys."""
    drop = tuple(short_key(k) + "=" for k in drop_keys)
    toks = [t for t in c.label.split(" ") if not t.startswith(drop)]
    return " ".join(toks) or c.label


def honest_ids(summary):
    return [a["id"] for a in summary.get("agents", []) if a.get("role") == "honest"]


def adversary_ids(summary):
    return [a["id"] for a in summary.get("agents", []) if str(a.get("role", "")).startswith("adv")]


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


def honest_return_curve(run_dir, summary):
    hon = set(honest_ids(summary))
    per_ep = {}
    for r in read_csv(os.path.join(run_dir, "episodes.csv")):
        if int(r["agent"]) in hon:
            per_ep.setdefault(int(r["episode"]), []).append(float(r["return"]))
    eps = sorted(per_ep)
    return np.array(eps), np.array([sum(per_ep[e]) / len(per_ep[e]) for e in eps])


def interval_curves(run_dir, summary):
    path = os.path.join(run_dir, "intervals.csv")
    if not os.path.exists(path):
        return None
    rows = read_csv(path)
    adv, hon = adversary_ids(summary), honest_ids(summary)
    ep = np.array([int(r["episode"]) for r in rows])

    def mean_of(ids):
        if not ids:
            return None
        return np.array([np.mean([float(r["agent%d" % i]) for i in ids]) for r in rows])

    return ep, mean_of(adv), mean_of(hon)


class Report:
    def __init__(self, out):
        self.out, self.lines, self.figs = out, [], 0

    def md(self, *lines):
        self.lines.extend(lines)

    def table(self, header, rows):
        self.md("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for r in rows:
            self.md("| " + " | ".join(str(x) for x in r) + " |")
        self.md("")

    def save(self, fig, name, caption):
        fname = f"fig-{name}.png"
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, fname), dpi=110)
        plt.close(fig)
        self.figs += 1
        self.md(f"![{caption}]({fname})", "", f"*{caption}*", "")


def slug(s):
    return "".join(ch if ch.isalnum() else "-" for ch in s).strip("-").lower()


# ----------------------------------------------------------------------------- figures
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
        path = os.path.join(c.run_dirs[0], "consensus.csv")
        if not os.path.exists(path):
            continue
        rows = read_csv(path)
        rnd = np.array([int(r["round"]) for r in rows])
        norm = np.array([fnum(r["norm"]) for r in rows], dtype=float)
        std = np.array([fnum(r["std"]) for r in rows], dtype=float)
        series.append((c, rnd, norm, std))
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


def fa_percent(c):
    fa = c.mean("detection_false_alarm_rate")
    return None if fa is None else 100 * fa


def rth_plot(rep, inp):
    # One line per combination of the other swept keys (e.g. coma.wait_train), r_th along it.
    groups = {}
    for c in inp.configs:
        groups.setdefault(rest_of(c.swept, RTH_KEY), []).append(c)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for other, cs in sorted(groups.items()):
        cs = sorted(cs, key=lambda c: fnum(c.swept[RTH_KEY]))
        pts = [(fa_percent(c), c.mean("detection_latency_episodes"), c) for c in cs]
        pts = [p for p in pts if p[0] is not None and p[1] is not None]
        if not pts:
            continue
        name = ", ".join(f"{short_key(k)}={v}" for k, v in other) or "r_th"
        ax.errorbar([p[0] for p in pts], [p[1] for p in pts],
                    xerr=[100 * (p[2].ci95("detection_false_alarm_rate") or 0) for p in pts],
                    yerr=[p[2].ci95("detection_latency_episodes") or 0 for p in pts],
                    marker="o", capsize=3, ls="-", label=name)
        for i, (a, b, c) in enumerate(pts):  # staggered so that close points stay legible
            ax.annotate(f"{c.swept[RTH_KEY]}", (a, b), textcoords="offset points",
                        xytext=(5, 5 + 9 * (i % 3)), fontsize=7)
    ax.set_xlabel("false-alarm rate (% of honest agent-rounds flagged)")
    ax.set_ylabel("detection latency (episodes)")
    ax.set_title(f"ComA detection latency against false positives ({inp.name})")
    ax.grid(alpha=0.3)
    if len(groups) > 1:
        ax.legend(fontsize=8)
    rep.save(fig, f"rth-{slug(inp.name)}", f"Detection latency against false positives, one "
             f"point per r_th (labels), one line per setting of the other swept keys, from "
             f"{inp.name}; error bars are the 95% confidence intervals of the mean (Student t) "
             f"over seeds; r_th values that never flag the "
             f"adversary have no latency and no point.")


def detector_of(c):
    """The detector of a config ("coma" for ComA-FedRL's Alg. 3) and its threshold's value."""
    cfg = c.summary.get("config", {})
    det = cfg.get("defense", {}).get("detector", "none")
    name = "coma" if det == "none" and c.info["strategy"] == "coma" else det
    if name not in DETECTOR_THRESHOLDS:
        return None, None
    sec, key = DETECTOR_THRESHOLDS[name].split(".")
    return name, cfg.get(sec, {}).get(key)


def network_of(c):
    net = c.summary.get("config", {}).get("network", {})
    if net.get("model", "ideal") == "ideal":
        return "ideal network"
    lat, bw = net.get("latency", ["?"]), net.get("bandwidth", ["?"])
    return f"{net.get('model')}, latency {'/'.join(map(str, lat))} s, {'/'.join(map(str, bw))} B/s"


def attack_start(c):
    """The episode from which the (first) adversary attacks."""
    return int(c.summary["config"]["adversary"]["start_episode"][0])


def detection_per_seed(c):
    """Per seed: (latency episodes, latency seconds, false-alarm rate) of the first adversary."""
    out = []
    for d in c.run_dirs:
        det = read_summary(d).get("detection") or {}
        adv = (det.get("adversaries") or [{}])[0]
        out.append((adv.get("latency_episodes"), adv.get("latency_seconds"),
                    det.get("false_alarm_rate")))
    return out


def detection_curves(rep, inp):
    """Per network: median detection latency (episodes, seconds) against the mean false-alarm
    rate, one line per detector and attack start, one point per threshold."""
    starts = sorted({attack_start(c) for c in inp.configs if c.info["n_adv"]})
    styles = ["-", "--", ":", "-."]
    markers = ["o", "s", "^", "D"]
    for net in sorted({network_of(c) for c in inp.configs}):
        lines = {}
        for c in inp.configs:
            name, th = detector_of(c)
            if name is None or network_of(c) != net or not c.info["n_adv"]:
                continue
            lines.setdefault((name, attack_start(c)), []).append((th, c))
        if not lines:
            continue
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
        rows, drawn = [], []
        for (name, start), pts in sorted(lines.items()):
            col = f"C{list(DETECTOR_THRESHOLDS).index(name)}"
            si = starts.index(start) % len(styles)
            xs, ye, ys, ths = [], [], [], []
            for th, c in sorted(pts, key=lambda p: fnum(p[0])):
                per = detection_per_seed(c)
                fa = [x[2] for x in per if x[2] is not None]
                le = [x[0] for x in per if x[0] is not None]
                ls = [x[1] for x in per if x[1] is not None]
                fa_pct = 100 * sum(fa) / len(fa) if fa else None
                med_e = float(np.median(le)) if le else None
                med_s = float(np.median(ls)) if ls else None
                rows.append([name, short_key(DETECTOR_THRESHOLDS[name]) + f" = {th}", start,
                             f"{len(le)}/{len(per)}", opt_num(med_e, "%.0f"), opt_num(med_s, "%.2f"),
                             opt_num(fa_pct, "%.2f", "%")])
                if med_e is None or fa_pct is None:
                    continue
                xs.append(fa_pct), ye.append(med_e), ys.append(med_s), ths.append(th)
            if not xs:
                continue
            label = f"{name}, attack from episode {start}"
            for ax, y in ((axes[0], ye), (axes[1], ys)):
                ax.plot(xs, y, color=col, ls=styles[si], marker=markers[si], ms=4, lw=1.2,
                        label=label)
            drawn.append((name, col, xs, ye, ys, ths))
        # Thresholds labelled on one line per detector: the one whose latency moves most.
        for name in DETECTOR_THRESHOLDS:
            mine = [d for d in drawn if d[0] == name]
            if not mine:
                continue
            _, col, xs, ye, ys, ths = max(mine, key=lambda d: (max(d[3]) - min(d[3]), len(d[2])))
            for ax, y in ((axes[0], ye), (axes[1], ys)):
                for a, b, th in zip(xs, y, ths):
                    ax.annotate(f"{th}", (a, b), textcoords="offset points", xytext=(4, 4),
                                fontsize=6, color=col)
        for ax, unit, lin in ((axes[0], "episodes", 1.0), (axes[1], "s, simulated", 0.01)):
            ax.set_xscale("symlog", linthresh=0.1)
            ax.set_yscale("symlog", linthresh=lin)
            ax.set_xlabel("false-alarm rate (% of honest agent-rounds flagged)")
            ax.set_ylabel(f"median detection latency ({unit})")
            ax.grid(alpha=0.3)
        axes[1].legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
        fig.suptitle(f"Detection latency against false alarms, {net} ({inp.name})")
        rep.save(fig, f"detection-curves-{slug(inp.name)}-{slug(net)}",
                 f"Median detection latency (over the seeds that detect; left: episodes, right: "
                 f"simulated seconds, both from the first attacking update to the server's "
                 f"decision) against the mean false-alarm rate, one point per threshold (values "
                 f"labelled on the line where latency moves most), one line per detector (colour) and "
                 f"attack start (style), {net}, from {inp.name}. A threshold that never flags "
                 f"the adversary has no point.")
        rep.md(f"Detection per threshold, {net}:", "")
        rep.table(["detector", "threshold", "attack from", "detected (seeds)",
                   "median latency (ep.)", "median latency (s)", "false-alarm rate"], rows)


def g_figures(rep):
    t, rounds = 100, 400
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for n in (4, 8, 12, 20, 50, 100):
        axes[0].plot(gfunc.g_over_rounds(1.0, n, t, rounds), label=f"n={n}")
    axes[0].set_xlabel("round k (linear alpha schedule, t = %d)" % t)
    axes[0].set_ylabel("g(1, n)")
    axes[0].set_title("g(lambda=1, n) over rounds")
    ns = np.arange(3, 101)
    axes[1].plot(ns, [gfunc.g_ss(1.0, n) for n in ns], label="g_ss(1, n) = (n-2)/n")
    axes[1].set_xlabel("n")
    axes[1].set_ylabel("g_ss(1, n)")
    axes[1].set_title("steady state at lambda = 1")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    rep.save(fig, "gk-graph-n", "Paper Fig. gk_graph_n from the closed form: g(lambda=1, n) over "
             "rounds and its steady state against n (larger n: g_ss nearer 1, a weaker attack).")
    n = 100
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for lam in (1, 10, 25, 50, 75, 99):
        axes[0].plot(gfunc.g_over_rounds(float(lam), n, t, rounds), label=f"lambda={lam}")
    axes[0].set_xlabel("round k (linear alpha schedule, t = %d)" % t)
    axes[0].set_ylabel("g(lambda, 100)")
    axes[0].set_title("g(lambda, n=100) over rounds")
    lams = np.linspace(0, n - 1, 100)
    axes[1].plot(lams, [gfunc.g_ss(lam, n) for lam in lams], label="g_ss(lambda, 100)")
    axes[1].plot(lams, [gfunc.g(lam, n) for lam in lams], ls=":", label="g at alpha = beta = 1/n")
    axes[1].set_xlabel("lambda")
    axes[1].set_ylabel("g_ss(lambda, 100)")
    axes[1].set_title("steady state at n = 100")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    rep.save(fig, "gk-graph-lambda", "Paper Fig. gk_graph_lambda from the closed form: "
             "g(lambda, n=100) over rounds and its steady state against lambda (linear, 0 at "
             "lambda = n-1).")


# ----------------------------------------------------------------------------- the paper's claims
# (strategy, attack, n, lambda, the paper's value); n or lambda None: any. GridWorld, one adversary.
PAPER_CLAIMS = [
    ("fedrl", "adaming", 12, 11.0, "> 96%"),
    ("fedrl", "random", 12, 11.0, "> 96%"),
    ("fedrl", "opposite_goal", 12, 11.0, "> 96%"),
    ("fedrl", "adaming", 12, 1.0, "98%"),
    ("fedrl", "random", 12, 1.0, "about half of AdAMInG's"),
    ("fedrl", "opposite_goal", 12, 1.0, "about half of AdAMInG's, slightly above Random"),
    ("fedrl", "adaming", 8, 1.0, "99.75%, consensus std 0.036"),
    ("fedrl", "adaming", 12, 2.0, "99.49%, consensus std 0.031"),
    ("coma", "adaming", None, None, "< 10%"),
    ("coma", "random", None, None, "< 10%"),
    ("coma", "opposite_goal", None, None, "< 10%"),
]


def claim_matches(claim, c):
    strat, attack, n, lam, _ = claim
    i = c.info
    if i["env"] != "gridworld" or i["n_adv"] != 1 or i["lambda"] is None:
        return False
    if i["aggregator"] != "mean":
        return False  # the paper's server is the smoothing average
    return (i["strategy"] == strat and i["attack"] == attack and (n is None or i["n"] == n) and
            (lam is None or float(i["lambda"]) == lam))


def paper_table(rep, inputs):
    rep.md("## The paper's numbers beside ours", "",
           "Paper: the values the paper reports (GridWorld, n = 12 unless stated, adversary "
           "agent 0). Ours: mean ± the half-width of the 95% confidence interval of the mean "
           "(Student t) over seeds, \"(n = k)\" where only k seeds gave a value, from every "
           "input config with the same "
           "strategy, attack, n and lambda (learning-rate and r_th sweeps are left out: they vary "
           "the setting on purpose).", "")
    rows = []
    for claim in PAPER_CLAIMS:
        strat, attack, n, lam, paper = claim
        setting = [STRATEGY_NAME[strat], ATTACK_NAME[attack], "any" if n is None else n,
                   "any" if lam is None else "%g" % lam, paper]
        found = [(inp, c) for inp in inputs if inp.kind() == "bars" for c in inp.configs
                 if claim_matches(claim, c)]
        if not found:
            rows.append(setting + ["not in the inputs", "", "", "", ""])
        for inp, c in found:
            rows.append(setting + [c.pm("p_sa", 100, "%.2f", "%"), c.pm("consensus_std"),
                                   c.info["lr"], c.seeds, f"{inp.name}: {c.label}"])
    rep.table(["strategy", "attack", "n", "lambda", "paper p_sa", "our p_sa",
               "our consensus std", "lr", "seeds", "input: config"], rows)
    rep.md("Paper claims without a single number: p_sa falls as the learning rate grows and as "
           "n grows (n = 4, 8, 12); under ComA-FedRL the adversary's mean communication "
           "interval is far above the others'.", "")
    rep.md("Paper, AutoNav (n = 4, adversary agent 3), MSF in metres:", "")
    cols = ["AdAMInG", "OppositeGoal", "Random", "No adv"]
    rep.table(["paper"] + cols,
              [[k] + [PAPER_AUTONAV_MSF[k][c] for c in cols] for k in PAPER_AUTONAV_MSF])
    autonav = [c for inp in inputs for c in inp.configs if c.info["env"] != "gridworld"]
    if not autonav:
        rep.md("Ours: no AutoNav runs among the inputs, so no MSF to compare.", "")


def monotone_note(series, key):
    """Per series (configs in the order of key's values): whether our p_sa falls as key grows."""
    notes = []
    for name, cs in series.items():
        y = [c.mean("p_sa") for c in cs]
        if None in y or len(y) < 2:
            continue
        falls = all(b <= a + 1e-12 for a, b in zip(y, y[1:]))
        notes.append(f"{name}: p_sa {'does not rise' if falls else 'does not fall throughout'} "
                     f"as {short_key(key)} grows ({', '.join(pct(v) for v in y)})")
    return notes


# ----------------------------------------------------------------------------- sections
def config_table(rep, inp):
    coma = any(c.info["strategy"] == "coma" or c.summary.get("detection") for c in inp.configs)
    header = ["config", "strategy", "attack", "n", "lambda", "lr", "seeds", "p_sa",
              "win ratio", "baseline win ratio", "consensus std", "consensus norm"]
    if coma:
        header += ["comm. interval adv.", "comm. interval honest", "detection latency (ep.)",
                   "false-alarm rate"]
    rows = []
    for c in inp.configs:
        r = [c.label, strategy_name(c), attack_name(c), c.info["n"], c.info["lambda"],
             c.info["lr"], c.seeds, c.pm("p_sa", 100, "%.2f", "%"), c.pm("win_ratio"),
             c.pm("baseline_win_ratio"), c.pm("consensus_std"), c.pm("consensus_norm")]
        if coma:
            r += [c.pm("mean_comm_adversarial", 1, "%.1f"), c.pm("mean_comm_honest", 1, "%.1f"),
                  c.pm("detection_latency_episodes", 1, "%.0f"),
                  c.pm("detection_false_alarm_rate", 100, "%.2f", "%")]
        rows.append(r)
    rep.table(header, rows)


def section(rep, inp):
    kind = inp.kind()
    keys = ", ".join(inp.keys) if inp.keys else "none (single runs)"
    rep.md(f"## {inp.name}", "", f"Input: `{inp.name}`; swept keys: {keys}; "
           f"{len(inp.configs)} config(s). ± is the half-width of the 95% confidence interval of "
           "the mean (Student t) over the seeds; \"(n = k)\": only k of the seeds gave a value "
           "(p_sa is undefined where the honest twin scores 0).", "")
    config_table(rep, inp)
    if kind == "detect":
        detection_curves(rep, inp)
    elif kind == "rth":
        rth_plot(rep, inp)
    elif kind.startswith("line:"):
        key = kind[5:]
        series = line_plot(rep, inp, key)
        notes = monotone_note(series, key)
        if notes:
            rep.md("Ours: " + "; ".join(notes) + ".", "")
        if key == "learner.lr":
            rep.md("Paper: p_sa falls as the learning rate grows.", "")
        else:
            rep.md("Paper: p_sa falls as n grows (n = 4, 8, 12).", "")
    else:
        for strat in ("fedrl", "coma"):
            cs = [c for c in inp.configs if c.info["strategy"] == strat]
            if cs:
                bars_by_attack(rep, inp, cs, STRATEGY_NAME[strat], f"{slug(inp.name)}-{strat}")
        consensus_bars(rep, inp)
    if kind == "detect":
        return  # no return or consensus curves (a config per threshold, network and start)
    return_curves(rep, inp)
    consensus_curves(rep, inp)
    interval_plot(rep, inp)


# ----------------------------------------------------------------------------- the grid
# A sweep over defense.aggregator (and ComA-FedRL) x attacks (scenarios/defenses/sweep-grid.toml):
# per number of adversaries a heatmap of p_sa (defense x attack), each defense's worst case over the
# attacks (p_sa, and the win ratio under attack by which the defenses are ranked, as ByzFL ranks
# aggregators by worst-case accuracy) and its cost without an adversary (its honest twin's win
# ratio against FedRL's mean).
GRID_DEFENSES = ("mean", "median", "trimmed_mean", "krum", "multi_krum", "geometric_median",
                 "centered_clipping", "norm_clipping")
GRID_ATTACKS = ("adaming", "random", "opposite_goal", "random_fixed", "ipm", "alie", "min_max",
                "min_sum", "sign_flip", "noise", "random_action", "reward_flip")
GRID_MEAN = "mean (FedRL)"
GRID_TARGET = ("adaming", 0.25)  # the bar: AdAMInG held to p_sa <= 25% (one adversary)


def grid_defense(c):
    """The server's rule of a config: FedRL with its aggregator, or ComA-FedRL."""
    agg = c.info["aggregator"]
    if c.info["strategy"] == "coma":
        return "ComA-FedRL" if agg == "mean" else f"ComA-FedRL + {agg}"
    return GRID_MEAN if agg == "mean" else agg


def grid_attack(c):
    """The attack of a config; * marks omniscient knowledge (it sees the round's honest updates)."""
    know = (c.summary.get("config", {}).get("adversary", {}).get("knowledge") or ["own"])[0]
    return attack_label(c.info["attack"]) + ("*" if know == "omniscient" else "")


def _grid_order(names, known, key):
    def rank(n):
        k = key(n)
        return (known.index(k) if k in known else len(known), names.index(n))
    return sorted(names, key=rank)


def is_grid(inp):
    if "defense.aggregator" not in inp.keys:
        return False
    cs = [c for c in inp.configs if c.info["n_adv"] > 0]
    return len({grid_defense(c) for c in cs}) >= 2 and len({grid_attack(c) for c in cs}) >= 2


class GridPanel:
    """The configs of one number of adversaries (and lambda): cells[defense][attack] = Config."""

    def __init__(self, n_adv, lam):
        self.n_adv, self.lam, self.cells = n_adv, lam, {}
        self.defenses, self.attacks = [], []

    def title(self, lams):
        t = f"{self.n_adv} adversar{'y' if self.n_adv == 1 else 'ies'}"
        return t + (f", lambda {self.lam:g}" if len(lams) > 1 and self.lam is not None else "")

    def tag(self, lams):
        lam = f"-l{self.lam:g}" if len(lams) > 1 and self.lam is not None else ""
        return f"adv{self.n_adv}{lam}"

    def worst(self, d, metric="p_sa"):
        """(value, attack, count): the attack with the highest mean p_sa against defense d (metric
        "win_ratio": the lowest mean win ratio under attack), and how many of the panel's attacks
        gave a value at all (value None where none did). Ties: the first attack in order."""
        vals = [(self.cells[d][a].mean(metric), a) for a in self.attacks if a in self.cells[d]]
        got = [(v, a) for v, a in vals if v is not None]
        if not got:
            return None, None, 0
        pick = max if metric == "p_sa" else min
        v, a = pick(got, key=lambda t: t[0])
        return v, a, len(got)

    def honest(self, d):
        """The config whose honest twin stands for defense d (every attack shares the same twin)."""
        for a in self.attacks:
            c = self.cells[d].get(a)
            if c is not None and c.mean("baseline_win_ratio") is not None:
                return c
        return None

    def _twins(self, d):
        """(defense d's honest twin, FedRL mean's), None where the panel has none."""
        return self.honest(d), self.honest(GRID_MEAN) if GRID_MEAN in self.cells else None

    def cost(self, d):
        """Defense d's honest win ratio over FedRL mean's (1.0: no cost; None: no reference)."""
        c, ref = self._twins(d)
        if c is None or ref is None or not ref.mean("baseline_win_ratio"):
            return None
        return c.mean("baseline_win_ratio") / ref.mean("baseline_win_ratio")

    def other_learner(self, d):
        """How defense d's learner differs from FedRL mean's (e.g. ComA-FedRL's own settings), so
        that its cost compares more than the rule; "" when they agree."""
        c, ref = self._twins(d)
        if c is None or ref is None:
            return ""
        mine, theirs = (x.summary.get("config", {}).get("learner", {}) for x in (c, ref))
        show = lambda v: json.dumps(v) if isinstance(v, bool) else str(v)  # noqa: E731
        diff = [f"{k} {show(mine.get(k))}" for k in sorted(set(mine) | set(theirs))
                if mine.get(k) != theirs.get(k)]
        return ("learner: " + ", ".join(diff)) if diff else ""

    def ranks(self):
        """Defenses ranked as ByzFL ranks aggregators, by their worst case over the attacks of what
        the users get, here the honest agents' win ratio under attack (1 = the highest worst-case
        win ratio; ties share a rank). Unlike p_sa, it does not reward a rule whose own honest
        federation learns nothing."""
        w = {d: self.worst(d, "win_ratio")[0] for d in self.defenses}
        better = lambda v: sum(1 for u in w.values() if u is not None and u > v)  # noqa: E731
        return {d: (None if v is None else 1 + better(v)) for d, v in w.items()}


def grid_panels(inp):
    panels = {}
    for c in inp.configs:
        if c.info["n_adv"] == 0:
            continue
        lam = fnum(c.info["lambda"]) if c.info["lambda"] is not None else None
        p = panels.setdefault((c.info["n_adv"], lam), GridPanel(c.info["n_adv"], lam))
        d, a = grid_defense(c), grid_attack(c)
        if a in p.cells.get(d, {}):
            sys.stderr.write(f"report.py: {inp.name}: '{c.label}' repeats defense {d} x attack "
                             f"{a} of '{p.cells[d][a].label}'; the grid keeps the first\n")
            continue
        if d not in p.defenses:
            p.defenses.append(d)
        if a not in p.attacks:
            p.attacks.append(a)
        p.cells.setdefault(d, {})[a] = c
    for p in panels.values():
        p.defenses = _grid_order(p.defenses, GRID_DEFENSES,
                                 lambda d: "mean" if d == GRID_MEAN else d)
        by_name = {grid_attack(c): c.info["attack"] for cs in p.cells.values() for c in cs.values()}
        p.attacks = _grid_order(p.attacks, GRID_ATTACKS, lambda a: by_name[a])
    return [panels[k] for k in sorted(panels, key=lambda k: (k[0], -1 if k[1] is None else k[1]))]


def grid_heatmap(rep, inp, p, lams):
    from matplotlib.colors import Normalize
    cols = p.attacks + ["worst case"]
    m = np.full((len(p.defenses), len(cols)), np.nan)
    for i, d in enumerate(p.defenses):
        for j, a in enumerate(p.attacks):
            c = p.cells[d].get(a)
            if c is not None and c.mean("p_sa") is not None:
                m[i, j] = 100 * c.mean("p_sa")
        w = p.worst(d)[0]
        if w is not None:
            m[i, -1] = 100 * w
    def ylabel(d):
        h = p.honest(d)
        return d if h is None else f"{d}\nhonest WR {h.mean('baseline_win_ratio'):.2f}"

    norm, cmap = Normalize(-100, 100), plt.get_cmap("RdBu_r").copy()
    cmap.set_bad("#d9d9d9")
    fig, ax = plt.subplots(figsize=(0.95 * len(cols) + 3.2, 0.62 * len(p.defenses) + 2.4))
    im = ax.imshow(np.ma.masked_invalid(m), cmap=cmap, norm=norm, aspect="auto")
    for i, d in enumerate(p.defenses):
        for j in range(len(cols)):
            c = p.cells[d].get(cols[j]) if j < len(p.attacks) else None
            if np.isnan(m[i, j]):
                txt, col = "n/a", "black"
            else:
                txt = "%d" % round(m[i, j])  # an int: no "-0"
                if c is not None and round(100 * (c.ci95("p_sa") or 0)) > 0:
                    txt += "\n±%.0f" % (100 * c.ci95("p_sa"))
                if c is not None and c.n("p_sa") is not None and c.n("p_sa") < c.seeds:
                    txt += f"\nn={c.n('p_sa')}"
                r, g, b, _ = cmap(norm(m[i, j]))
                col = "white" if 0.299 * r + 0.587 * g + 0.114 * b < 0.5 else "black"
            ax.text(j, i, txt, ha="center", va="center", fontsize=7.5, color=col, linespacing=0.95)
    ax.axvline(len(p.attacks) - 0.5, color="black", lw=2)
    ax.set_xticks(range(len(cols)), cols, rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(p.defenses)), [ylabel(d) for d in p.defenses], fontsize=8)
    ax.set_xlabel("attack (* omniscient: it sees the round's honest updates)")
    ax.set_ylabel("defense")
    ax.set_title(f"p_sa (%) per defense and attack, {p.title(lams)} ({inp.name})", fontsize=10)
    cb = fig.colorbar(im, ax=ax, fraction=0.035, pad=0.02)
    cb.set_label("p_sa (%): red the attack wins, blue the run beats its honest twin", fontsize=8)
    seeds = sorted({c.seeds for cs in p.cells.values() for c in cs.values()})
    rep.save(fig, f"grid-{slug(inp.name)}-{p.tag(lams)}",
             f"p_sa per defense x attack with {p.title(lams)}, from {inp.name}: mean over "
             f"{'/'.join(map(str, seeds))} seed(s), ± the half-width of the 95% confidence "
             f"interval of the mean (Student t), n=k where only k seeds gave a p_sa, n/a where "
             f"none did (the honest twin won nothing); last column: the worst case over the "
             f"attacks; under each defense its honest twin's win ratio (WR, mean over the seeds). "
             f"Colours are clipped to [-100, 100].")


def grid_table(rep, p):
    ranks = p.ranks()
    header = ["defense"] + p.attacks + ["worst case", "worst-case win ratio", "rank",
                                         "honest win ratio", "vs FedRL mean"]
    rows = []
    for d in p.defenses:
        r = [d] + [p.cells[d][a].pm("p_sa", 100, "%.1f", "%") if a in p.cells[d] else "-"
                   for a in p.attacks]
        w, wa, k = p.worst(d)
        if w is None:
            r.append("n/a")
        else:
            r.append("%.1f%% (%s)" % (100 * w, wa) + ("" if k == len(p.attacks) else
                                                      f" of {k} attacks"))
        w, wa, k = p.worst(d, "win_ratio")
        r.append("n/a" if w is None else "%.3f (%s)" % (w, wa))
        r.append("-" if ranks[d] is None else ranks[d])
        h, cost = p.honest(d), p.cost(d)
        r.append("n/a" if h is None else h.pm("baseline_win_ratio"))
        other = p.other_learner(d)
        r.append("n/a" if cost is None else "%.3f" % cost + (f" ({other})" if other else ""))
        rows.append(r)
    rep.table(header, rows)


def grid_notes(p):
    """Sentences computed from the panel: the best worst cases, and the AdAMInG bar with the
    worst seed of each defense that meets it on average."""
    notes = []
    ranks = p.ranks()
    best = [d for d in p.defenses if ranks[d] == 1]
    if best:
        w, wa, _ = p.worst(best[0], "win_ratio")
        notes.append(f"rank 1 (highest worst-case win ratio): {', '.join(best)} ({w:.3f}, under "
                     f"{wa})")
    w = {d: p.worst(d)[0] for d in p.defenses}
    low = min((v for v in w.values() if v is not None), default=None)
    if low is not None:
        ds = [d for d in p.defenses if w[d] == low]
        notes.append(f"lowest worst-case p_sa: {', '.join(ds)} ({pct(low)}, under "
                     f"{p.worst(ds[0])[1]})")
    attack, bar = GRID_TARGET
    name = attack_label(attack)
    if p.n_adv == 1 and name in p.attacks:
        held = []
        for d in p.defenses:
            c = p.cells[d].get(name)
            if c is None or c.mean("p_sa") is None or c.mean("p_sa") > bar:
                continue
            per_seed = [float(v) for v in (read_summary(r).get("p_sa") for r in c.run_dirs)
                        if v is not None]
            held.append(f"{d} ({pct(c.mean('p_sa'))}, at most {pct(max(per_seed))} over "
                        f"{len(per_seed)} seed(s))")
        notes.append(f"{name} held to p_sa <= {100 * bar:.0f}% on average by: " +
                     (", ".join(held) if held else "none"))
    return notes


def grid_section(rep, inp):
    panels = grid_panels(inp)
    lams = sorted({p.lam for p in panels if p.lam is not None})
    rep.md(f"## {inp.name}: attacks x defenses", "",
           f"Input: `{inp.name}`; swept keys: {', '.join(inp.keys)}; {len(inp.configs)} config(s). "
           "Per number of adversaries: p_sa (mean ± the half-width of the 95% confidence interval "
           "of the mean, Student t, over the seeds; \"(n = k)\": only k seeds gave a value) per "
           "defense and attack; the worst case over the attacks (the attack with the highest mean "
           "p_sa) and of the honest agents' win ratio under attack (the attack leaving the "
           "lowest), the defenses ranked by the worst-case win ratio (1 = best), as ByzFL ranks "
           "aggregators by worst-case accuracy; and each defense's cost without an adversary: its "
           f"honest twin's win ratio, and that win ratio over {GRID_MEAN}'s (1.000: no cost). A * "
           "marks an omniscient attack.", "")
    for p in panels:
        rep.md(f"### {p.title(lams)}", "")
        grid_heatmap(rep, inp, p, lams)
        grid_table(rep, p)
        notes = grid_notes(p)
        if notes:
            rep.md("Ours: " + "; ".join(notes) + ".", "")
    rep.md(f"All configs of {inp.name}:", "")
    config_table(rep, inp)


def build(paths, out):
    os.makedirs(out, exist_ok=True)
    inputs, runs = [], []
    for p in paths:
        if os.path.exists(os.path.join(p, "aggregate.csv")):
            inputs.append(load_sweep(p))
        elif os.path.exists(os.path.join(p, "summary.json")):
            runs.append(p)
        else:
            raise SystemExit(f"report.py: {p} holds neither aggregate.csv (a sweep) nor "
                             "summary.json (a run)")
    if runs:
        inputs.append(load_runs(runs))
    inputs = [i for i in inputs if i.configs]
    rep = Report(out)
    rep.md("# fedrl report: the paper's figures and tables", "",
           "Generated by `fedrl report` (analysis/report.py) from: " +
           ", ".join(f"`{os.path.basename(os.path.normpath(p))}`" for p in paths) + ". "
           "Every number comes from these inputs except those marked as the paper's. "
           "p_sa = 1 - WR_adv / WR (win ratio under attack over the no-adversary twin's).", "")
    paper_table(rep, inputs)
    rep.md("## The paper's g(lambda, n) (closed form)", "",
           "g(lambda, n) = |alpha - beta lambda/(n-1)| + |beta (1 - lambda/(n-1)) (n-2)|, "
           "beta = (1 - alpha)/(n - 1); at alpha = beta = 1/n, g_ss = (n-1-lambda)/n "
           f"(e.g. g_ss(1, 12) = {gfunc.g_ss(1, 12):.4f}, g_ss(11, 12) = {gfunc.g_ss(11, 12):.4f}).",
           "")
    g_figures(rep)
    for inp in inputs:
        (grid_section if is_grid(inp) else section)(rep, inp)
    path = os.path.join(out, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(rep.lines) + "\n")
    return path, rep.figs


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="*", help="run or sweep directories")
    ap.add_argument("--out", default="report", help="report directory (default: report)")
    ap.add_argument("--check-g", action="store_true", help="check g against its closed forms")
    a = ap.parse_args(argv)
    if a.check_g:
        bad = gfunc.check()
        for b in bad:
            print("FAIL", b)
        print("g(lambda, n): %s" % ("ok" if not bad else f"{len(bad)} failure(s)"))
        return 1 if bad else 0
    if not a.dirs:
        ap.error("give at least one run or sweep directory")
    path, nfig = build(a.dirs, a.out)
    print(f"report: {path} ({nfig} figures)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
