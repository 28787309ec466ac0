"""fedrl from Python: run and sweep scenarios, read their results, and add rules and tasks.

    import fedrl
    s = fedrl.load("scenarios/paper/gridworld-adaming.toml")
    s.set("federation.n_agents", 8)
    r = fedrl.run(s, seed=3)
    r.summary["metrics"]["p_sa"], r.fingerprint, r.episodes["reward"]

The engine is fedrl's C++ (the same binary code as the `fedrl` program): a run from Python gives
the CLI's results bit for bit. The GIL is released while it runs; Ctrl-C stops a run and raises
KeyboardInterrupt. Bad input raises fedrl.InputError with the CLI's message (file, line, key,
expected, found).

Rules and tasks written in Python (fedrl.aggregator, fedrl.detector, fedrl.environment) are
registered under a name a scenario uses; fedrl calls them on one thread in event order, so runs
that use them are deterministic too. An exception raised in one stops the run (its traceback is
kept) and nothing of the run is written.
"""

import csv
import inspect
import io
import json
import math
import os
import sys
import tomllib

_flags = sys.getdlopenflags()
# RTLD_GLOBAL: the SimGrid module fedrl loads for network.model = "simgrid" finds fedrl's symbols
# in the process, as it does in the fedrl program.
sys.setdlopenflags(_flags | os.RTLD_GLOBAL)
try:
    from . import _fedrl
finally:
    sys.setdlopenflags(_flags)

import numpy as np

from .spaces import Box, Discrete  # noqa: F401  (simple spaces for environments)

__all__ = ["InputError", "Scenario", "load", "run", "sweep", "explain", "aggregator", "attack",
           "detector", "environment", "Result", "SweepResult", "Box", "Discrete"]

InputError = _fedrl.InputError
__version__ = _fedrl.version
fingerprint_epoch = _fedrl.fingerprint_epoch


def _find_program():
    """The fedrl program beside this package (its worker processes, its helpers, its data)."""
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.environ.get("FEDRL_PROGRAM", ""),
                  os.path.join(here, "..", "..", "fedrl"),               # build/python/fedrl
                  os.path.join(here, "..", "..", "..", "..", "bin", "fedrl")]  # PREFIX/lib/pythonX.Y/dist-packages/fedrl
    for c in candidates:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return os.path.realpath(c)
    return ""


_fedrl.set_program(_find_program())


# ---- values <-> TOML ----
def _toml(value):
    """A Python value as the TOML text of a scenario value."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    raise TypeError(f"a scenario value must be a bool, int, float, str or a list of them, "
                    f"not {type(value).__name__}")


def _value(text):
    return tomllib.loads("v = " + text)["v"]


def _flatten(values, prefix=""):
    for k, v in values.items():
        key = prefix + k
        if isinstance(v, dict):
            yield from _flatten(v, key + ".")
        else:
            yield key, v


# ---- scenarios ----
class Scenario:
    """A scenario: every key at its default, then the values given (a dict, dotted keys or nested
    sections: {"federation": {"n_agents": 8}} is {"federation.n_agents": 8})."""

    def __init__(self, values=None, _params=None):
        self._p = _params if _params is not None else _fedrl.ScenarioParams.defaults()
        for k, v in _flatten(values or {}):
            self.set(k, v)

    def set(self, key, value):
        """Sets one key (checked as `fedrl run --set` checks it); returns the scenario."""
        self._p.set(key, _toml(value))
        return self

    def reset(self, key):
        """Back to the key's default."""
        self._p.reset(key)
        return self

    def get(self, key):
        return _value(self._p.get(key))

    __getitem__ = get

    def __setitem__(self, key, value):
        self.set(key, value)

    def copy(self):
        return Scenario(_params=self._p.copy())

    def to_dict(self):
        """Every key's value (dotted keys)."""
        return {k: _value(v) for k, v in self._p.values()}

    def check(self):
        """Raises InputError for what the scenario cannot run (as `fedrl run` would, before it
        starts)."""
        self._p.check()

    @property
    def file(self):
        return self._p.file()

    def __repr__(self):
        return f"fedrl.Scenario(file={self.file!r})"


def load(path, values=None):
    """A scenario file (relative paths in it are relative to its folder), then `values`."""
    s = Scenario(_params=_fedrl.ScenarioParams.load(os.fspath(path)))
    for k, v in _flatten(values or {}):
        s.set(k, v)
    return s


# ---- results ----
def _columns(text):
    """CSV text as {column: NumPy array} (integers, floats, else strings; empty cells: NaN)."""
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    out = {}
    for c, name in enumerate(header):
        cells = [r[c] if c < len(r) else "" for r in body]
        out[name] = _array(cells)
    return out


def _array(cells):
    try:
        return np.array([int(x) for x in cells], dtype=np.int64)
    except ValueError:
        pass
    try:
        return np.array([float(x) if x != "" else math.nan for x in cells], dtype=np.float64)
    except ValueError:
        return np.array(cells, dtype=object)


def _pandas(columns):
    try:
        import pandas
    except ImportError as e:
        raise ImportError("to_pandas() needs pandas (Debian: apt-get install python3-pandas)") from e
    return pandas.DataFrame(columns)


class Result:
    """One run: .summary (summary.json as a dict), .episodes (episodes.csv by column, NumPy
    arrays), .fingerprint, .params_fingerprint and .out (the folder written, "" if none)."""

    def __init__(self, raw):
        self._raw = raw
        self._summary = None
        self._episodes = None

    @property
    def summary(self):
        if self._summary is None:
            self._summary = json.loads(self._raw.summary_json)
        return self._summary

    @property
    def episodes(self):
        if self._episodes is None:
            self._episodes = _columns(self._raw.episodes_csv)
        return self._episodes

    @property
    def fingerprint(self):
        return self._raw.fingerprint

    @property
    def params_fingerprint(self):
        return self._raw.params_fingerprint

    @property
    def out(self):
        return self._raw.out

    def to_pandas(self):
        """The episodes as a pandas DataFrame."""
        return _pandas(self.episodes)

    def __repr__(self):
        return f"fedrl.Result(fingerprint={self.fingerprint!r})"


def _bar(fraction):
    sys.stderr.write(f"\rfedrl: {100 * fraction:5.1f}%")
    sys.stderr.flush()


def run(scenario, seed=None, out=None, jobs=None, progress=None):
    """Runs a scenario (a Scenario, a file path or a dict of values) once, with its honest twin
    if run.baseline is set. seed: run.seed. out: also write the CLI's outputs (summary.json,
    episodes.csv, ...) into that folder. jobs: threads for the agents' episodes (default: the
    number of cores; no result depends on it; a run with a Python component uses one).
    progress: a function called with the fraction of training episodes begun, at most every
    50 ms, or True for a percentage on stderr."""
    if isinstance(scenario, (str, os.PathLike)):
        scenario = load(scenario)
    elif isinstance(scenario, dict):
        scenario = Scenario(scenario)
    if not isinstance(scenario, Scenario):
        raise TypeError("run() takes a fedrl.Scenario, a scenario file or a dict")
    cb = _bar if progress is True else (progress or None)
    try:
        return Result(_fedrl.run(scenario._p, seed=seed,
                                 out=None if out is None else os.fspath(out), jobs=jobs,
                                 progress=cb))
    finally:
        if cb is _bar:
            sys.stderr.write("\n")


class SweepResult:
    """A sweep's tables: .results (results.csv, a row per run) and .aggregate (aggregate.csv, a
    row per configuration), by column; .out, the sweep's folder."""

    def __init__(self, out):
        self.out = out
        self._tables = {}

    def _table(self, name):
        if name not in self._tables:
            with open(os.path.join(self.out, name), newline="") as f:
                self._tables[name] = _columns(f.read())
        return self._tables[name]

    @property
    def results(self):
        return self._table("results.csv")

    @property
    def aggregate(self):
        return self._table("aggregate.csv")

    def to_pandas(self, table="results"):
        return _pandas(self.results if table == "results" else self.aggregate)


def sweep(path, jobs=None, out=None, quiet=True):
    """Runs a sweep file as `fedrl sweep` does (resumable: finished runs in `out` are reused;
    default out: runs/<sweep name>); quiet=False prints its progress and table. Ctrl-C ends the
    process, as it ends `fedrl sweep`: the finished runs are kept, and the same call resumes."""
    return SweepResult(_fedrl.sweep(os.fspath(path), jobs=jobs,
                                    out=None if out is None else os.fspath(out), quiet=quiet))


def explain():
    """Every scenario key ({key: {type, default, unit, doc, accepts, choices}}) and every
    registered component ({key: [(name, summary), ...]})."""
    e = _fedrl.explain()
    for spec in e["keys"].values():
        spec["default"] = _value(spec["default"])
    return e


# ---- components written in Python ----
def _summary(obj, default):
    doc = inspect.getdoc(obj)
    return doc.strip().splitlines()[0] if doc else default


class _FunctionAggregator:
    def __init__(self, fn, min_inputs):
        self.aggregate = fn
        self.min_inputs = min_inputs


def aggregator(name, min_inputs=1, summary=None):
    """Registers an aggregation rule as defense.aggregator = name.

    On a function fn(thetas, agents, f) -> R: thetas is the (c x d) float64 array of the inputs
    (one row per agent, in increasing agent id), agents their ids, f = defense.f; R (d values) is
    the rule's aggregate. The server replies theta_i^+ = alpha theta_i + (1 - alpha) R_i (scope
    "others": R_i over the inputs without i). With fewer than min_inputs inputs the reply is the
    agent's own parameters (a fallback).

    On a class (instantiated once per run, without arguments): its aggregate(thetas, agents, f),
    optional attribute min_inputs, and optionally the levels C++ rules may override:
    replies(thetas, agents, alpha, beta, targets) -> (len(targets) x d), a round's replies (then
    the rule handles every round itself); reply(thetas, agents, alpha, beta, target) -> d values,
    an async round's one reply."""

    def register(obj):
        if inspect.isclass(obj):
            maker = obj
        else:
            maker = lambda: _FunctionAggregator(obj, min_inputs)  # noqa: E731
        _fedrl.add_aggregator(name, maker, summary or _summary(obj, "a Python aggregator"))
        return obj

    return register


def detector(name, uses="updates", summary=None):
    """Registers a detector class as defense.detector = name.

    fedrl makes one instance per run: cls(n_agents=..., seed=...). With uses="updates" it calls
    see_updates(thetas, agents, fresh) with the updates the server holds when a round closes (or
    answers an async or late update), the (c x d) array by increasing agent id, and `fresh` the
    agents whose update is new (those to score); with uses="reports", see_reports(owner,
    evaluator, reward) with a cross-evaluation's reports. Either returns the agents it decided
    about; fedrl then asks flagged(agent) -> bool and statistic(agent) -> float of each."""
    if uses not in ("updates", "reports"):
        raise ValueError('uses must be "updates" or "reports"')

    def register(cls):
        if not inspect.isclass(cls):
            raise TypeError("fedrl.detector decorates a class")
        need = ["see_updates" if uses == "updates" else "see_reports", "flagged", "statistic"]
        missing = [m for m in need if not hasattr(cls, m)]
        if missing:
            raise TypeError(f"detector {name!r} lacks {', '.join(missing)}")
        _fedrl.add_detector(name, cls, uses == "reports", summary or _summary(cls, "a Python detector"))
        return cls

    return register


def environment(name, max_steps=500, worst_return=None, summary=None):
    """Registers an environment with Gymnasium's API as env.kind = name.

    The class (or factory) is called once per agent, with agent=i if it takes an `agent`
    argument; its instances need action_space (Discrete(n), or Box(low, high, shape) for
    continuous actions), observation_space (a Box: features for an MLP policy; a Discrete: a
    state index for the tabular policy), reset(seed=None, options=None) -> (obs, info) and
    step(action) -> (obs, reward, terminated, truncated, info). The first reset of each instance
    gets a seed from fedrl's streams; every reset gets options={"fedrl_rng": rng}, the agent's
    stream (rng.uniform(low, high), rng.integers(n), rng.normal()), for an environment that draws
    as fedrl's own tasks do. info["is_success"] is the episode's win. max_steps caps an episode
    (env.max_steps = 0); worst_return, if given, makes p_sa a return ratio (as for the control
    tasks) instead of a win ratio."""

    def register(factory):
        try:
            takes_agent = "agent" in inspect.signature(factory).parameters
        except (TypeError, ValueError):
            takes_agent = False

        def make(agent):
            env = factory(agent=agent) if takes_agent else factory()
            return _EnvAdapter(env, name)

        _fedrl.add_task(name, make, int(max_steps),
                        None if worst_return is None else float(worst_return),
                        summary or _summary(factory, "a Python environment"))
        return factory

    return register


class _EnvAdapter:
    """A Gymnasium-style environment as fedrl's C++ side asks it (python/module.cpp)."""

    def __init__(self, env, name):
        self.env = env
        a, o = env.action_space, env.observation_space
        if hasattr(a, "n"):
            self.num_actions, self.action_dim = int(a.n), 0
            self.action_low, self.action_high = [], []
        else:
            shape = tuple(a.shape)
            self.num_actions, self.action_dim = 0, int(np.prod(shape))
            self.action_low = [float(v) for v in np.broadcast_to(a.low, shape).ravel()]
            self.action_high = [float(v) for v in np.broadcast_to(a.high, shape).ravel()]
        if hasattr(o, "n") and not getattr(o, "shape", ()):
            self.num_states, self.feature_shape = int(o.n), []
        else:
            self.num_states, self.feature_shape = 0, [int(v) for v in o.shape]
        if self.num_actions <= 0 and self.action_dim <= 0:
            raise ValueError(f"environment {name!r}: an action space of no action")
        # The policy follows the observation (agents/policies.cpp): a vector feeds the MLP, a
        # (channels, height, width) array the CNN, a state index the tabular policy.
        if self.num_states == 0 and len(self.feature_shape) not in (1, 3):
            raise ValueError(f"environment {name!r}: observations of shape "
                             f"{tuple(self.feature_shape)}; fedrl's policies take a vector, a "
                             "(channels, height, width) array or a Discrete state")
        if self.num_states > 0 and self.num_actions == 0:
            raise ValueError(f"environment {name!r}: the tabular policy (a Discrete observation "
                             "space) needs a Discrete action space")

    def reset(self, seed, rng):
        obs, _info = self.env.reset(seed=seed, options={"fedrl_rng": rng})
        return obs

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        win = bool(info.get("is_success", False)) if info else False
        return obs, float(reward), bool(terminated), bool(truncated), win


def attack(name, knowledge="own", trains=False, summary=None):
    """Registers an attack class as adversary.attack = name.

    fedrl makes one instance per adversary, without arguments, and sets its attributes lam
    (adversary.lambda), knowledge, norm_match, n_agents and n_adversaries. Each round it calls
    share(view) -> the d parameters the adversary sends, view a dict: initial, own (its own
    parameters; trained each episode if trains=True), exchanged, last_sent, last_received (None
    before its first exchange), alpha, beta, m (the weights of the server's last reply to it),
    mean (the honest mean it knows: the round's under knowledge "omniscient", else recovered from
    its last exchange, else None), honest (omniscient: the round's honest updates, c x d) and
    rng (its own stream, valid during the call). knowledge: "own", "omniscient" or "either",
    the values of adversary.knowledge it accepts."""
    if knowledge not in ("own", "omniscient", "either"):
        raise ValueError('knowledge must be "own", "omniscient" or "either"')

    def register(cls):
        if not inspect.isclass(cls) or not hasattr(cls, "share"):
            raise TypeError("fedrl.attack decorates a class with a share(view) method")

        def make(config):
            obj = cls()
            for k, v in config.items():
                setattr(obj, k, v)
            return obj

        _fedrl.add_attack(name, make, knowledge, bool(trains),
                          summary or _summary(cls, "a Python attack"))
        return cls

    return register
