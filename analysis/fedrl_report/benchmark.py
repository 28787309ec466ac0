"""The detection benchmark (SPEC 13; scenarios/detection/benchmark.toml): per detector and cell
(learner, population, attack, attack start, round mode) over the seeds: detected (every adversary
flagged for good at the end), latency (honest episodes, server rounds, simulated seconds: the
median over the detecting seeds of the latest-caught adversary's), false alarms (per honest
agent-episode, mean over seeds) and p_sa (mean over seeds). The bar: detected on at least 4 of 5
seeds, median latency at most 50 honest episodes, false alarms at most 1%, p_sa at most 10% (a
cell whose twins win nothing has no p_sa and does not meet it). Per
detector its worst case and its rank; the best detector per cell; a figure of latency against
false alarms over every cell; every cell in benchmark-cells-<input>.csv."""
import csv
import os

import matplotlib.pyplot as plt
import numpy as np

from .formats import opt_num, slug
from .inputs import read_summary

BAR = {"seeds": 4, "latency": 50.0, "false_alarms": 0.01, "p_sa": 0.10}
AXES = ("learner", "population", "attack", "start", "rounds")


def is_benchmark(inp):
    return all(k in inp.keys for k in ("defense.detector", "federation.n_agents",
                                       "adversary.attack", "federation.rounds"))


def learner_of(summary):
    lr = summary.get("config", {}).get("learner", {})
    return "coma-learner" if lr.get("normalize_returns") else "fedrl-learner"


def per_seed(run_dir):
    """(detected, latency episodes, rounds, seconds, false alarms, p_sa) of one run; latency of the
    adversary caught last (None unless every adversary is caught)."""
    s = read_summary(run_dir)
    det = s.get("detection") or {}
    advs = det.get("adversaries") or []
    caught = advs and all(a.get("detected_seconds") is not None for a in advs)
    lat = [None, None, None]
    if caught:
        last = max(advs, key=lambda a: (a.get("latency_seconds") is None,
                                        a.get("latency_seconds") or 0))
        lat = [last.get("latency_episodes"), last.get("latency_rounds"),
               last.get("latency_seconds")]
    return (bool(caught), *lat, det.get("false_alarm_rate"), s.get("p_sa"))


def median(xs):
    xs = [x for x in xs if x is not None]
    return float(np.median(xs)) if xs else None


def mean(xs):
    xs = [x for x in xs if x is not None]
    return float(np.mean(xs)) if xs else None


def cells_of(inp):
    rows = []
    for c in inp.configs:
        s = c.summary
        cfg = s.get("config", {})
        n = cfg.get("federation", {}).get("n_agents")
        n_adv = len(cfg.get("adversary", {}).get("agents", []))
        seeds = [per_seed(d) for d in c.run_dirs]
        det = [x for x in seeds if x[0]]
        row = {
            "detector": cfg.get("defense", {}).get("detector"),
            "learner": learner_of(s),
            "population": f"n={n} adv={n_adv}",
            "n": n, "n_adv": n_adv,
            # A mixed set (benchmark-mixed.toml): its attacks in order of first use, joined by +.
            "attack": "+".join(dict.fromkeys(cfg.get("adversary", {}).get("attack", ["?"]))),
            "start": int(cfg.get("adversary", {}).get("start_episode", [1])[0]),
            "rounds": cfg.get("federation", {}).get("rounds"),
            "seeds": len(seeds), "detected": len(det),
            "latency_episodes": median([x[1] for x in det]),
            "latency_rounds": median([x[2] for x in det]),
            "latency_seconds": median([x[3] for x in det]),
            "false_alarms": mean([x[4] for x in seeds]),
            "false_alarms_max": max([x[4] for x in seeds if x[4] is not None], default=None),
            "p_sa": mean([x[5] for x in seeds]),
        }
        row["meets"] = meets(row)
        rows.append(row)
    return rows


def meets(r):
    return (r["detected"] >= BAR["seeds"] / 5 * r["seeds"] and r["latency_episodes"] is not None
            and r["latency_episodes"] <= BAR["latency"] and r["false_alarms"] is not None
            and r["false_alarms"] <= BAR["false_alarms"]
            and r["p_sa"] is not None and r["p_sa"] <= BAR["p_sa"])


def cell_key(r):
    return tuple(r[a] for a in AXES)


def fails(r):
    """Which parts of the bar a cell misses."""
    out = []
    if r["detected"] < BAR["seeds"] / 5 * r["seeds"]:
        out.append(f"detected {r['detected']}/{r['seeds']}")
    elif r["latency_episodes"] is None or r["latency_episodes"] > BAR["latency"]:
        out.append(f"latency {opt_num(r['latency_episodes'], '%.0f')}")
    if r["false_alarms"] is not None and r["false_alarms"] > BAR["false_alarms"]:
        out.append(f"false alarms {100 * r['false_alarms']:.1f}%")
    if r["p_sa"] is None:
        out.append("p_sa undefined (the twins win nothing)")
    elif r["p_sa"] > BAR["p_sa"]:
        out.append(f"p_sa {100 * r['p_sa']:.0f}%")
    return ", ".join(out)


def pct(x, fmt="%.2f"):
    return "n/a" if x is None else (fmt % (100 * x)) + "%"


def write_cells(rep, rows, name):
    path = os.path.join(rep.out, f"benchmark-cells-{slug(name)}.csv")
    cols = ["detector", *AXES, "seeds", "detected", "latency_episodes", "latency_rounds",
            "latency_seconds", "false_alarms", "false_alarms_max", "p_sa", "meets"]
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in sorted(rows, key=lambda r: (r["detector"], cell_key(r))):
            w.writerow(["" if r[c] is None else r[c] for c in cols])
    return os.path.basename(path)


def benchmark_section(rep, inp):
    rows = cells_of(inp)
    if not rows:
        return
    dets = sorted({r["detector"] for r in rows})
    cells = sorted({cell_key(r) for r in rows}, key=str)
    by = {(r["detector"], cell_key(r)): r for r in rows}
    rep.md(f"## Detection benchmark: {inp.name}", "",
           f"{len(dets)} detectors x {len(cells)} cells (learner x population x attack x attack "
           f"start x round mode), {max(r['seeds'] for r in rows)} seeds each. Detected: every "
           "adversary flagged for good at the end; latency: of the adversary caught last, median "
           "over the detecting seeds, in honest episodes (median over honest agents of the "
           "episodes each completed from the attack's start to the decision), server rounds and "
           "simulated seconds; false alarms: honest agent-episodes flagged, mean over seeds; "
           "p_sa: mean over seeds. The bar: detected on >= 4 of 5 seeds, latency <= 50 honest "
           "episodes, false alarms <= 1%, p_sa <= 10%. Every cell: "
           f"`{write_cells(rep, rows, inp.name)}`.", "")
    # Per detector: cells met, worst case, rank.
    summary = []
    for d in dets:
        mine = [r for r in rows if r["detector"] == d]
        met = sum(r["meets"] for r in mine)
        worst = max(mine, key=lambda r: (r["p_sa"] if r["p_sa"] is not None else -1,
                                         -r["detected"]))
        summary.append([d, met, len(mine), mean([r["false_alarms"] for r in mine]),
                        max(r["false_alarms"] or 0 for r in mine),
                        median([r["latency_episodes"] for r in mine]),
                        sum(r["detected"] for r in mine) / max(1, sum(r["seeds"] for r in mine)),
                        worst])
    order = sorted(summary, key=lambda s: (-s[1], s[7]["p_sa"] or 0))
    rank = {s[0]: i + 1 for i, s in enumerate(order)}
    rep.md("Per detector (rank: by cells meeting the bar, then by the worst case's p_sa):", "")
    rep.table(["detector", "cells meeting the bar", "detected (runs)", "median latency (honest "
               "ep.)", "false alarms, mean (max cell)", "worst case (highest p_sa)", "rank"],
              [[s[0], f"{s[1]}/{s[2]}", pct(s[6], "%.0f"), opt_num(s[5], "%.0f"),
                f"{pct(s[3])} ({pct(s[4])})",
                f"{', '.join(str(s[7][a]) for a in AXES)}: p_sa {pct(s[7]['p_sa'], '%.0f')}, "
                f"detected {s[7]['detected']}/{s[7]['seeds']}", rank[s[0]]]
               for s in sorted(summary, key=lambda s: rank[s[0]])])
    # Cells met per axis value, per detector, and by the best detector of each cell.
    best = {}
    for k in cells:
        ok = [d for d in dets if by.get((d, k)) and by[(d, k)]["meets"]]
        best[k] = ok
    for ax_i, ax in enumerate(AXES):
        vals = sorted({k[ax_i] for k in cells}, key=lambda v: (str(type(v)), v))
        table = []
        for v in vals:
            ks = [k for k in cells if k[ax_i] == v]
            line = [str(v)]
            for d in dets:
                line.append(f"{sum(1 for k in ks if by.get((d, k)) and by[(d, k)]['meets'])}"
                            f"/{len(ks)}")
            line.append(f"{sum(1 for k in ks if best[k])}/{len(ks)}")
            table.append(line)
        rep.md(f"Cells meeting the bar by {ax}:", "")
        rep.table([ax, *dets, "any detector"], table)
    # The best detector per cell (by the bar, then the lowest p_sa, then latency), counted.
    counts = {}
    for k in cells:
        cand = [by[(d, k)] for d in dets if (d, k) in by]
        pick = min(cand, key=lambda r: (not r["meets"], r["p_sa"] if r["p_sa"] is not None else 9,
                                        r["latency_episodes"] if r["latency_episodes"] is not None
                                        else 1e9))
        counts.setdefault(pick["detector"], [0, 0])
        counts[pick["detector"]][0 if pick["meets"] else 1] += 1
    rep.md("The best detector per cell (meeting the bar first, then the lowest p_sa, then the "
           "lowest latency): how many cells each is best in, meeting the bar or not:", "")
    rep.table(["detector", "best, meets the bar", "best, misses it"],
              [[d, counts.get(d, [0, 0])[0], counts.get(d, [0, 0])[1]] for d in dets])
    missed = [k for k in cells if not best[k]]
    if missed:
        reasons = {}
        for k in missed:
            r = min((by[(d, k)] for d in dets if (d, k) in by),
                    key=lambda r: (r["p_sa"] if r["p_sa"] is not None else 9))
            first = fails(r).split(",")[0]
            why = next((w for w in ("detected", "latency", "false alarms", "p_sa")
                        if first.startswith(w)), "?")
            reasons.setdefault(why, []).append(k)
        rep.md(f"{len(missed)} of {len(cells)} cells are met by no detector; what the best of "
               "them misses first: " + "; ".join(f"{why} ({len(ks)} cells)"
                                                for why, ks in sorted(reasons.items())) + ".", "")
    # Latency against false alarms over every cell.
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for i, d in enumerate(dets):
        pts = [(100 * r["false_alarms"], r["latency_episodes"]) for r in rows
               if r["detector"] == d and r["false_alarms"] is not None
               and r["latency_episodes"] is not None]
        if pts:
            ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=8, alpha=0.5,
                       color=f"C{i}", label=f"{d} ({len(pts)} cells)")
    ax.axvline(100 * BAR["false_alarms"], color="grey", lw=0.8, ls="--")
    ax.axhline(BAR["latency"], color="grey", lw=0.8, ls="--")
    ax.set_xscale("symlog", linthresh=0.1)
    ax.set_xlim(left=0)
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set_xlabel("false alarms (% of honest agent-episodes, mean over seeds)")
    ax.set_ylabel("median latency (honest episodes)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title(f"Detection benchmark: latency against false alarms ({inp.name})")
    rep.save(fig, f"benchmark-latency-false-alarms-{slug(inp.name)}",
             "Every benchmark cell with a latency (detected on at least one seed), one point per "
             "detector and cell: median latency in honest episodes against the mean false-alarm "
             "rate; dashed: the bar (50 episodes, 1%); negative: flagged for good before the "
             "attack started. Cells never detected have no point.")
