"""The report's assembly: which inputs the given directories are, the section of each input (a
grid's own, or the figures its swept keys call for), and report.md from the paper's table, the g
figures and those sections."""
import os
import shutil
import tempfile

from .benchmark import benchmark_section, is_benchmark
from .curves import CONTROL_TASKS, curves_section, has_curves
from .detection import detection_curves, rth_plot
from .document import Report, config_table
from .figures import (bars_by_attack, consensus_bars, consensus_curves, interval_plot,
                      line_plot, return_curves)
from .formats import STRATEGY_NAME, pct, short_key, slug
from .grid import grid_section, is_grid
from .inputs import BadInput, load_runs, load_sweep
from .paper import g_section, paper_table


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


def section(rep, inp):
    kind = inp.kind()
    keys = ", ".join(inp.keys) if inp.keys else "none (single runs)"
    rep.md(f"## {inp.name}", "", f"Input: `{inp.name}`; swept keys: {keys}; "
           f"{len(inp.configs)} config(s). ± is the half-width of the 95% confidence interval of "
           "the mean (Student t) over the seeds; \"(n = k)\": only k of the seeds gave a value "
           "(p_sa is undefined where the honest twin scores 0).", "")
    if inp.configs and inp.configs[0].info["env"] in CONTROL_TASKS:
        if has_curves(inp):
            curves_section(rep, inp, inp.configs[0].summary.get("target_return", 475.0))
        return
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


def build(paths, out):
    """Writes out/report.md and its figures from the run and sweep directories paths; returns
    the path of report.md and the number of figures. Everything is written into a temporary
    folder beside out and moved into out only once the report is whole: an input found bad
    (BadInput) on the way leaves nothing behind."""
    inputs, runs = [], []
    for p in paths:
        if os.path.isfile(os.path.join(p, "aggregate.csv")):
            inputs.append(load_sweep(p))
        elif os.path.isfile(os.path.join(p, "summary.json")):
            runs.append(p)
        else:
            raise BadInput(f"{p}: expected a sweep directory (aggregate.csv) or a run directory "
                           "(summary.json), found neither")
    if runs:
        inputs.append(load_runs(runs))
    inputs = [i for i in inputs if i.configs]
    if os.path.exists(out) and not os.path.isdir(out):
        raise BadInput(f"--out: expected a directory, found \"{out}\" (a file)")
    parent = os.path.dirname(os.path.abspath(out))
    try:
        os.makedirs(parent, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".report-", dir=parent)
    except OSError as e:
        raise BadInput(f"--out: expected a directory fedrl can write, found \"{out}\" ({e.strerror})") from None
    try:
        n = write_report(paths, inputs, tmp)
        os.makedirs(out, exist_ok=True)
        for name in sorted(os.listdir(tmp)):  # figures first, report.md last
            if name != "report.md":
                os.replace(os.path.join(tmp, name), os.path.join(out, name))
        os.replace(os.path.join(tmp, "report.md"), os.path.join(out, "report.md"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return os.path.join(out, "report.md"), n


def write_report(paths, inputs, out):
    """report.md and its figures into out; returns the number of figures."""
    rep = Report(out)
    rep.md("# fedrl report: the paper's figures and tables", "",
           "Generated by `fedrl report` (analysis/report.py) from: " +
           ", ".join(f"`{os.path.basename(os.path.normpath(p))}`" for p in paths) + ". "
           "Every number comes from these inputs except those marked as the paper's. "
           "p_sa = 1 - WR_adv / WR (win ratio under attack over the no-adversary twin's).", "")
    paper_table(rep, inputs)
    g_section(rep)
    for inp in inputs:
        if is_benchmark(inp):
            benchmark_section(rep, inp)
            continue
        control = inp.configs[0].info["env"] in CONTROL_TASKS  # curves, not the GridWorld grid
        (grid_section if is_grid(inp) and not control else section)(rep, inp)
    rep.write()
    return rep.figs
