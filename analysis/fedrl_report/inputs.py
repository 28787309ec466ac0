"""Reading the report's inputs: fedrl sweep directories (aggregate.csv, results.csv, runs/) and
run directories (summary.json), each gathered into an Input of Configs, and the CSVs a run
writes over training (episodes.csv, intervals.csv, consensus.csv) as arrays.

What a sweep holds is read from its swept-key columns (those between label and seeds in
aggregate.csv) and from each config's resolved parameters in its first seed's summary.json.
"""
import csv
import io
import json
import math
import os
import sys

import numpy as np

from .formats import num

LINE_KEYS = ("learner.lr", "federation.n_agents")  # x axes of the paper's line figures
RTH_KEY = "coma.r_th"
# Each detector's threshold (SPEC 11): a sweep over one of them draws detection curves.
DETECTOR_THRESHOLDS = {"cusum": "defense.cusum_h", "reward_cusum": "defense.reward_h",
                       "coma": RTH_KEY}


class BadInput(Exception):
    """A report input that cannot be read: its message names the file (and the line and column
    or key where it applies), what was expected and what was found. report.py exits 2 with it and
    writes nothing."""


def shown(text, limit=60):
    """A found value for a message: control characters escaped, long text cut."""
    t = repr(text)[1:-1] if isinstance(text, str) else repr(text)
    return t if len(t) <= limit else t[:limit] + "... (%d characters)" % len(text)


def fnum(s):
    """A cell's number; None for an empty cell, null, or anything that is not a finite number."""
    if s is None or s == "":
        return None
    try:
        v = float(s)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def checked_num(path, line, col, text, integer=False):
    """A cell that must be empty, null (fedrl's non-finite value) or a finite number."""
    if text is None or text == "" or text == "null":
        return None
    try:
        v = int(text) if integer else float(text)
    except ValueError:
        v = None
    if v is None or not math.isfinite(v):
        what = "an integer" if integer else "a finite number, empty or null"
        raise BadInput(f"{path}:{line}: {col}: expected {what}, found \"{shown(text)}\"")
    return v


def read_csv(path, required=(), numeric=(), integer=()):
    """The rows of a CSV file with a header as dicts; the header must hold `required`, and the
    columns `numeric` (or whose name passes it, a function) and `integer` of every row must be
    numbers. Raises BadInput naming the file, line and column."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        raise BadInput(f"{path}: expected a file, found nothing (no such file)") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: expected a readable UTF-8 CSV file, found {shown(str(e))}") from None
    if "\0" in text:
        raise BadInput(f"{path}:{text[:text.index(chr(0))].count(chr(10)) + 1}: expected text, "
                       "found a NUL byte")
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if not header:
        raise BadInput(f"{path}:1: expected a header line, found an empty file")
    missing = [c for c in required if c not in header]
    if missing:
        raise BadInput(f"{path}:1: expected the columns {', '.join(required)}, found no column "
                       f"\"{missing[0]}\"")
    is_num = numeric if callable(numeric) else (lambda c: c in numeric)
    rows = []
    for row in reader:
        line = reader.line_num
        if not row:
            continue
        if len(row) != len(header):
            raise BadInput(f"{path}:{line}: expected {len(header)} fields (the header's columns), "
                           f"found {len(row)}")
        d = dict(zip(header, row))
        for c in header:
            if c in integer:
                checked_num(path, line, c, d[c], integer=True)
            elif is_num(c):
                checked_num(path, line, c, d[c])
        rows.append(d)
    return rows


def read_summary(run_dir):
    """A run's summary.json, checked for what the report reads: an object with a config object,
    an agents array and numbers (or null) where fedrl writes numbers."""
    path = os.path.join(run_dir, "summary.json")
    try:
        with open(path, encoding="utf-8") as f:
            s = json.load(f)
    except FileNotFoundError:
        raise BadInput(f"{path}: expected a run's summary.json, found nothing (no such file)") from None
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}:{e.lineno}:{e.colno}: expected JSON, found {shown(e.msg)}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: expected a readable UTF-8 file, found {shown(str(e))}") from None
    if not isinstance(s, dict):
        raise BadInput(f"{path}: expected a JSON object, found {type(s).__name__}")
    if not isinstance(s.get("config"), dict):
        found = "nothing" if "config" not in s else shown(json.dumps(s["config"]))
        raise BadInput(f"{path}: config: expected an object (the resolved parameters), found {found}")
    if not isinstance(s.get("agents", []), list):
        raise BadInput(f"{path}: agents: expected an array, found {shown(json.dumps(s['agents']))}")
    for key in ("win_ratio", "baseline_win_ratio", "p_sa", "consensus_std", "consensus_norm",
                "policy_disagreement"):
        v = s.get(key)
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or
                              not math.isfinite(v)):
            raise BadInput(f"{path}: {key}: expected a finite number or null, found "
                           f"{shown(json.dumps(v))}")
    for a in s.get("agents", []):
        if not isinstance(a, dict) or not isinstance(a.get("id"), int):
            raise BadInput(f"{path}: agents: expected objects with an integer id, found "
                           f"{shown(json.dumps(a))}")
    return s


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
        return sorted({c.swept[key] for c in self.configs},
                      key=lambda v: (fnum(v) is None, fnum(v), v))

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


def metric_column(c):
    return c.endswith(("_mean", "_std", "_n", "_ci95"))


def load_sweep(path):
    agg_path = os.path.join(path, "aggregate.csv")
    agg = read_csv(agg_path, required=("config", "label", "seeds"), numeric=metric_column,
                   integer=("config", "seeds"))
    header = list(agg[0].keys()) if agg else []
    if agg and header.index("seeds") < header.index("label"):
        raise BadInput(f"{agg_path}:1: expected the swept keys between label and seeds, found "
                       "seeds before label")
    keys = header[header.index("label") + 1:header.index("seeds")] if agg else []
    results = read_csv(os.path.join(path, "results.csv"), required=("run", "config", "seed"),
                       integer=("run", "config", "seed"))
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
              "policy_disagreement", "eval_return", "baseline_eval_return"):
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


# ----------------------------------------------------------------------------- a run's curves
def honest_ids(summary):
    return [a["id"] for a in summary.get("agents", []) if a.get("role") == "honest"]


def adversary_ids(summary):
    return [a["id"] for a in summary.get("agents", []) if str(a.get("role", "")).startswith("adv")]


def read_episodes(run_dir):
    """A run's episodes.csv, checked: episode and agent integers, return a finite number."""
    return read_csv(os.path.join(run_dir, "episodes.csv"), required=("episode", "agent", "return"),
                    numeric=("return",), integer=("episode", "agent"))


def honest_return_curve(run_dir, summary):
    hon = set(honest_ids(summary))
    per_ep = {}
    for r in read_episodes(run_dir):
        if int(r["agent"]) in hon and r["return"] not in ("", "null"):
            per_ep.setdefault(int(r["episode"]), []).append(float(r["return"]))
    eps = sorted(per_ep)
    return np.array(eps), np.array([sum(per_ep[e]) / len(per_ep[e]) for e in eps])


def interval_curves(run_dir, summary):
    path = os.path.join(run_dir, "intervals.csv")
    if not os.path.exists(path):
        return None
    adv, hon = adversary_ids(summary), honest_ids(summary)
    rows = read_csv(path, required=["episode"] + ["agent%d" % i for i in adv + hon],
                    numeric=lambda c: c.startswith("agent"), integer=("episode",))
    ep = np.array([int(r["episode"]) for r in rows])

    def mean_of(ids):
        if not ids:
            return None
        return np.array([np.mean([float(r["agent%d" % i]) for i in ids]) for r in rows])

    return ep, mean_of(adv), mean_of(hon)


def consensus_curve(run_dir):
    """(round, norm, std) arrays from a run's consensus.csv (non-numbers as nan), or None."""
    path = os.path.join(run_dir, "consensus.csv")
    if not os.path.exists(path):
        return None
    rows = read_csv(path, required=("round", "norm", "std"), numeric=("norm", "std"),
                    integer=("round",))
    rnd = np.array([int(r["round"]) for r in rows])
    norm = np.array([fnum(r["norm"]) for r in rows], dtype=float)
    std = np.array([fnum(r["std"]) for r in rows], dtype=float)
    return rnd, norm, std
