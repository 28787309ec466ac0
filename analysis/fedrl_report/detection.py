"""Detection: how fast a detector flags the adversary against how often it flags honest agents.
ComA-FedRL's r_th trade-off (a sweep over coma.r_th), and per network the detection curves of
every detector over its threshold (a sweep over defense.cusum_h or defense.reward_h), with their
table per threshold."""
import matplotlib.pyplot as plt
import numpy as np

from .formats import opt_num, short_key, slug
from .inputs import DETECTOR_THRESHOLDS, RTH_KEY, fnum, read_summary, rest_of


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
    ax.set_xlabel("false-alarm rate (% of honest agent-episodes flagged)")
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
                             f"{len(le)}/{len(per)}", opt_num(med_e, "%.0f"),
                             opt_num(med_s, "%.2f"), opt_num(fa_pct, "%.2f", "%")])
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
            ax.set_xlabel("false-alarm rate (% of honest agent-episodes flagged)")
            ax.set_ylabel(f"median detection latency ({unit})")
            ax.grid(alpha=0.3)
        axes[1].legend(fontsize=6, loc="center left", bbox_to_anchor=(1.02, 0.5))
        fig.suptitle(f"Detection latency against false alarms, {net} ({inp.name})")
        rep.save(fig, f"detection-curves-{slug(inp.name)}-{slug(net)}",
                 f"Median detection latency (over the seeds that detect; left: episodes, right: "
                 f"simulated seconds, both from the first attacking update to the server's "
                 f"decision) against the mean false-alarm rate, one point per threshold (values "
                 f"labelled on the line where latency moves most), one line per detector (colour) "
                 f"and attack start (style), {net}, from {inp.name}. A threshold that never flags "
                 f"the adversary has no point.")
        rep.md(f"Detection per threshold, {net}:", "")
        rep.table(["detector", "threshold", "attack from", "detected (seeds)",
                   "median latency (ep.)", "median latency (s)", "false-alarm rate"], rows)
