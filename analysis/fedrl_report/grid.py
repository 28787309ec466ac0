"""The attack x defense grid: a sweep over defense.aggregator (and ComA-FedRL) x attacks
(scenarios/defenses/sweep-grid.toml). Per number of adversaries (and lambda) a heatmap of p_sa
(defense x attack), each defense's worst case over the attacks (p_sa, and the win ratio under
attack by which the defenses are ranked, as ByzFL ranks aggregators by worst-case accuracy) and
its cost without an adversary (its honest twin's win ratio against FedRL's mean)."""
import json
import sys

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import Normalize

from .document import config_table
from .formats import attack_label, pct, slug
from .inputs import fnum, read_summary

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
