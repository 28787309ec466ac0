"""The Python module (python/): run by ctest (label python) with PYTHONPATH at build/python,
FEDRL_SOURCE_DIR the source tree and FEDRL_PROGRAM the fedrl program."""

import json
import math
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import fedrl

SRC = os.environ.get("FEDRL_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PROGRAM = os.environ.get("FEDRL_PROGRAM", os.path.join(SRC, "build", "fedrl"))
PAPER = os.path.join(SRC, "scenarios", "paper", "gridworld-adaming.toml")
sys.path.insert(0, os.path.join(SRC, "examples", "python"))


def cli_summary(tmp_path, scenario, *args):
    out = tmp_path / "cli"
    subprocess.run([PROGRAM, "run", scenario, "--out", str(out), "--quiet", *args], check=True,
                   stdout=subprocess.DEVNULL)
    with open(out / "summary.json") as f:
        return json.load(f)


def test_run_gives_the_cli_fingerprint(tmp_path):
    cli = cli_summary(tmp_path, PAPER, "--seed", "3")
    r = fedrl.run(fedrl.load(PAPER), seed=3, out=tmp_path / "py")
    assert r.fingerprint == cli["fingerprint"]
    assert r.summary["p_sa"] == cli["p_sa"]
    # The same outputs as the CLI's, byte for byte but the run's own paths.
    assert (tmp_path / "py" / "episodes.csv").read_bytes() == \
        (tmp_path / "cli" / "episodes.csv").read_bytes()
    # 12 agents x 1000 episodes; agent 0 is the adversary, episodes 1..1000 each.
    assert len(r.episodes["agent"]) == 12000
    assert r.episodes["episode"].min() == 1 and r.episodes["episode"].max() == 1000
    assert np.all(np.bincount(r.episodes["agent"]) == 1000)
    df = r.to_pandas()
    assert list(df.columns) == list(r.episodes) and len(df) == 12000
    assert df.groupby("agent")["win"].mean()[1] == pytest.approx(r.episodes["win"][1::12].mean())


def test_scenario_values_and_jobs_do_not_change_results():
    s = fedrl.Scenario({"federation": {"n_agents": 4}, "run.episodes": 50, "env.kind": "gridworld"})
    assert s["federation.n_agents"] == 4 and s.get("run.episodes") == 50
    a = fedrl.run(s, jobs=1)
    b = fedrl.run(s.copy().set("run.seed", 1), jobs=2)
    assert a.fingerprint == b.fingerprint
    c = fedrl.run(s, seed=2, jobs=1)
    assert c.fingerprint != a.fingerprint


def test_errors_carry_the_cli_message(tmp_path):
    with pytest.raises(fedrl.InputError, match=r"federation\.n_agents: expected an integer"):
        fedrl.Scenario({"federation.n_agents": 0})
    with pytest.raises(fedrl.InputError, match="unknown key"):
        fedrl.Scenario({"federation.agents": 3})
    bad = tmp_path / "bad.toml"
    bad.write_text("[federation]\nn_agents = 2\n[adversary]\nagents = [5]\n")
    with pytest.raises(fedrl.InputError, match=r"bad\.toml.*adversary\.agents"):
        fedrl.run(fedrl.load(bad), out=tmp_path / "never")
    assert not (tmp_path / "never").exists()
    assert isinstance(fedrl.InputError("x"), ValueError)


class PyMean:
    """The paper's smoothing average in Python, as fedrl's mean computes it: a round's replies
    alpha x_i + beta (S - x_i), S the sum of all inputs in agent order; an async reply
    alpha x_i + beta (the sum of the others in agent order)."""

    def aggregate(self, thetas, agents, f):
        s = thetas[0].copy()
        for row in thetas[1:]:
            s += row
        return s / len(thetas)

    def replies(self, thetas, agents, alpha, beta, targets):
        s = np.zeros(thetas.shape[1])
        for row in thetas:
            s += row
        at = {a: k for k, a in enumerate(agents)}
        return np.array([alpha * thetas[at[t]] + beta * (s - thetas[at[t]]) for t in targets])


fedrl.aggregator("py_mean")(PyMean)


@pytest.mark.parametrize("rounds", ["sync", "deadline"])
def test_python_mean_gives_the_mean_fingerprint(rounds):
    s = fedrl.load(PAPER, {"federation.rounds": rounds, "run.episodes": 300})
    c = fedrl.run(s)
    p = fedrl.run(s.copy().set("defense.aggregator", "py_mean"))
    assert p.fingerprint == c.fingerprint


def test_python_median_function_matches_the_cpp_median():
    @fedrl.aggregator("py_median", min_inputs=3)
    def median(thetas, agents, f):
        return np.median(thetas, axis=0)

    s = fedrl.load(PAPER, {"run.episodes": 200, "defense.f": 1})
    c = fedrl.run(s.copy().set("defense.aggregator", "median"))
    p = fedrl.run(s.copy().set("defense.aggregator", "py_median"))
    assert p.params_fingerprint == c.params_fingerprint
    assert p.summary["p_sa"] == c.summary["p_sa"]


def test_an_exception_in_a_rule_stops_the_run_and_writes_nothing(tmp_path):
    @fedrl.aggregator("py_broken")
    def broken(thetas, agents, f):
        if len(thetas) > 2:
            raise ZeroDivisionError("broken on purpose")
        return thetas.mean(axis=0)

    s = fedrl.load(PAPER, {"defense.aggregator": "py_broken", "run.episodes": 20})
    with pytest.raises(ZeroDivisionError, match="broken on purpose") as e:
        fedrl.run(s, out=tmp_path / "out")
    assert "broken" in "".join(str(t.name) for t in e.traceback)
    assert not (tmp_path / "out").exists()

    @fedrl.aggregator("py_short")
    def short(thetas, agents, f):
        return thetas[0][:3]

    with pytest.raises(TypeError, match=r"py_short.*1-D array of \d+ numbers"):
        fedrl.run(s.copy().set("defense.aggregator", "py_short"))


def test_a_builtin_name_cannot_be_replaced():
    with pytest.raises(ValueError, match="built-in"):
        fedrl.aggregator("mean")(lambda t, a, f: t[0])


def test_python_detector_flags_the_adversary():
    seen = []

    @fedrl.detector("py_norm")
    class NormDetector:
        """flags an update whose norm is over 3 times the median norm of the view"""

        def __init__(self, n_agents, seed):
            self.flags = [False] * n_agents
            self.stat = [0.0] * n_agents

        def see_updates(self, thetas, agents, fresh):
            norms = np.linalg.norm(thetas, axis=1)
            med = np.median(norms)
            for a, n in zip(agents, norms):
                if a in fresh:
                    self.stat[a] = n / med if med > 0 else 0.0
                    self.flags[a] = self.stat[a] > 3.0
            seen.append(len(fresh))
            return [int(a) for a in fresh]

        def flagged(self, agent):
            return self.flags[agent]

        def statistic(self, agent):
            return self.stat[agent]

    s = fedrl.load(PAPER, {"defense.detector": "py_norm", "run.episodes": 100,
                           "run.baseline": False, "adversary.lambda": 11.0})
    r = fedrl.run(s)
    d = r.summary["detection"]
    assert seen and d["detector"] == "py_norm"
    # AdAMInG at lambda 11 sends -11 x the others' mean, 11 times their norm once they agree:
    # flagged within the first rounds, and no honest agent ever.
    assert 1 <= d["adversaries"][0]["detected_round"] <= 5
    assert all(h["episodes_flagged"] == 0 for h in d["honest"])
    names = [n for n, _ in fedrl.explain()["components"]["defense.detector"]]
    assert "py_norm" in names


def test_python_cartpole_reproduces_the_cpp_task():
    import cartpole_env  # noqa: F401  (registers py_cartpole)

    s = fedrl.load(os.path.join(SRC, "scenarios", "control", "cartpole-lone.toml"),
                   {"run.episodes": 60, "run.curve_every": 0})
    c = fedrl.run(s)
    p = fedrl.run(s.copy().set("env.kind", "py_cartpole"))
    assert np.array_equal(c.episodes["return"], p.episodes["return"])
    assert np.array_equal(c.episodes["steps"], p.episodes["steps"])
    assert c.params_fingerprint == p.params_fingerprint
    assert c.episodes["return"].max() > c.episodes["return"].min()  # it learns something


def test_sweep_tables(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(f'scenario = "{PAPER}"\nseeds = 2\n[set]\n"run.episodes" = 50\n'
                     '"run.baseline" = false\n[grid]\n"federation.n_agents" = [4, 6]\n')
    res = fedrl.sweep(sweep, jobs=2, out=tmp_path / "out")
    assert len(res.results["seed"]) == 4
    assert sorted(res.results["seed"].tolist()) == [1, 1, 2, 2]
    assert len(res.aggregate["config"]) == 2
    one = fedrl.run(fedrl.load(PAPER, {"run.episodes": 50, "run.baseline": False,
                                       "federation.n_agents": 6}), seed=2)
    k = [i for i in range(4) if res.results["seed"][i] == 2 and
         res.results["federation.n_agents"][i] == 6][0]
    assert res.results["win_ratio"][k] == pytest.approx(one.summary["win_ratio"], abs=5e-7)


def test_explain():
    e = fedrl.explain()
    assert e["keys"]["federation.n_agents"]["default"] == 12
    assert e["keys"]["defense.aggregator"]["type"] == "string"
    assert "mean" in e["keys"]["defense.aggregator"]["choices"]


def test_ctrl_c_stops_a_run():
    s = fedrl.load(PAPER, {"run.episodes": 200000, "run.baseline": False})
    timer = threading.Timer(0.5, lambda: signal.raise_signal(signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        fedrl.run(s, jobs=1)
    timer.join()


def test_a_simgrid_run_loads_the_module_in_the_python_process(tmp_path):
    scenario = os.path.join(SRC, "scenarios", "examples", "contention-simgrid.toml")
    cli = cli_summary(tmp_path, scenario, "--set", "run.episodes=20")
    r = fedrl.run(fedrl.load(scenario, {"run.episodes": 20}))
    assert r.fingerprint == cli["fingerprint"]


@fedrl.attack("py_adaming")
class PyAdaming:
    """AdAMInG in Python: -lambda times the honest mean recovered from the last exchange"""

    def share(self, view):
        if view["mean"] is None:
            return view["initial"]
        return -self.lam * view["mean"]


@pytest.mark.parametrize("rounds", ["sync", "async"])
def test_python_adaming_gives_the_adaming_fingerprint(rounds):
    s = fedrl.load(PAPER, {"federation.rounds": rounds, "run.episodes": 300,
                           "adversary.lambda": 2.0})
    c = fedrl.run(s)
    p = fedrl.run(s.copy().set("adversary.attack", "py_adaming"))
    assert p.fingerprint == c.fingerprint
    assert p.summary["p_sa"] == c.summary["p_sa"]


def test_python_omniscient_attack_sees_the_honest_round():
    calls = []

    @fedrl.attack("py_alie_like", knowledge="omniscient")
    class MeanMinusStd:
        def share(self, view):
            h = view["honest"]
            calls.append(h.shape)
            assert np.allclose(view["mean"], h.mean(axis=0))
            return view["mean"] - 1.0 * h.std(axis=0, ddof=1)

    s = fedrl.load(PAPER, {"adversary.attack": "py_alie_like", "adversary.knowledge": "omniscient",
                           "run.episodes": 30, "run.baseline": False})
    fedrl.run(s)
    assert calls and all(c[0] == 11 for c in calls)  # the 11 honest agents of 12, every round
    with pytest.raises(fedrl.InputError, match="adversary.knowledge"):
        fedrl.run(s.copy().set("adversary.knowledge", "own"))


def test_a_mean_function_gives_the_mean_fingerprint_under_scope_all():
    # Scope all: one R = the mean of all m inputs for every reply, which both rules compute as a
    # sum in agent order over m (NumPy's mean over axis 0 adds the rows in order).
    fedrl.aggregator("py_mean_fn")(lambda thetas, agents, f: thetas.mean(axis=0))
    s = fedrl.load(PAPER, {"defense.scope": "all", "run.episodes": 300})
    c = fedrl.run(s)
    p = fedrl.run(s.copy().set("defense.aggregator", "py_mean_fn"))
    assert p.fingerprint == c.fingerprint


def test_progress_is_reported_in_order():
    seen = []
    s = fedrl.load(PAPER, {"run.episodes": 20000, "run.baseline": False})
    fedrl.run(s, jobs=1, progress=seen.append)
    assert seen and all(0.0 <= f <= 1.0 for f in seen)
    assert seen == sorted(seen)


def test_an_environment_no_policy_can_take_is_refused():
    @fedrl.environment("py_matrix_obs")
    class MatrixObs:
        action_space = fedrl.Discrete(2)
        observation_space = fedrl.Box(0.0, 1.0, shape=(3, 4))

        def reset(self, seed=None, options=None):
            return np.zeros((3, 4), dtype=np.float32), {}

        def step(self, action):
            return np.zeros((3, 4), dtype=np.float32), 0.0, True, False, {}

    with pytest.raises(ValueError, match=r"observations of shape \(3, 4\)"):
        fedrl.run({"env.kind": "py_matrix_obs", "federation.n_agents": 2, "run.episodes": 2})


def test_an_observation_unlike_its_space_is_refused():
    @fedrl.environment("py_short_obs")
    class ShortObs:
        action_space = fedrl.Discrete(2)
        observation_space = fedrl.Box(0.0, 1.0, shape=(4,))

        def reset(self, seed=None, options=None):
            return np.zeros(3, dtype=np.float32), {}

        def step(self, action):
            return np.zeros(3, dtype=np.float32), 0.0, True, False, {}

    with pytest.raises(ValueError, match="an observation of 3 values, its observation_space has 4"):
        fedrl.run({"env.kind": "py_short_obs", "federation.n_agents": 2, "run.episodes": 2})


def test_no_component_is_registered_during_a_run():
    @fedrl.aggregator("py_registers")
    def registers(thetas, agents, f):
        fedrl.aggregator("py_late")(lambda t, a, f: t[0])
        return thetas.mean(axis=0)

    s = fedrl.load(PAPER, {"defense.aggregator": "py_registers", "run.episodes": 5})
    with pytest.raises(RuntimeError, match="cannot register 'py_late' while a run is in progress"):
        fedrl.run(s)
    assert "py_late" not in [n for n, _ in fedrl.explain()["components"]["defense.aggregator"]]
