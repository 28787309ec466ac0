"""What a run started from Python costs beside the CLI's: the paper GridWorld FedRL run
(scenarios/paper/gridworld-fedrl.toml, outputs written), interleaved, median of N rounds:
  cli      `fedrl run ... --out D --quiet`, the whole process;
  python   fedrl.run(load(...), out=D) in a running interpreter (import done);
  process  `python3 -c "import fedrl; fedrl.run(...)"`, the whole process.
Usage: PYTHONPATH=build/python python3 tools/bench_python.py [N]"""

import os
import statistics
import subprocess
import sys
import tempfile
import time

import fedrl

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
SCENARIO = os.path.join(ROOT, "scenarios", "paper", "gridworld-fedrl.toml")
PROGRAM = os.environ.get("FEDRL_PROGRAM", os.path.join(ROOT, "build", "fedrl"))


def timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def main(n):
    tmp = tempfile.mkdtemp()
    s = fedrl.load(SCENARIO)
    code = f"import fedrl; fedrl.run(fedrl.load({SCENARIO!r}), out={tmp + '/p'!r})"
    t = {"cli": [], "python": [], "process": []}
    for k in range(n):
        t["cli"].append(timed(lambda: subprocess.run(
            [PROGRAM, "run", SCENARIO, "--out", tmp + "/c", "--quiet"], check=True,
            stdout=subprocess.DEVNULL)))
        t["python"].append(timed(lambda: fedrl.run(s, out=tmp + "/i")))
        t["process"].append(timed(lambda: subprocess.run([sys.executable, "-c", code], check=True)))
    cli = statistics.median(t["cli"])
    for name, v in t.items():
        m = statistics.median(v)
        print(f"{name:>8}: {1000 * m:7.1f} ms (median of {n}; {100 * (m / cli - 1):+6.1f}% vs cli)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
