#!/usr/bin/env bash
# Times the paper GridWorld FedRL job as whole processes, side by side: `fedrl run
# scenarios/paper/gridworld-fedrl.toml` (12 agents x 1000 episodes, then 100 evaluation
# episodes each) and tools/numpy_reference.py (the same job in NumPy), and prints the ratio of
# their mean wall times. Uses hyperfine if installed, else a loop with `date`.
# Usage: tools/compare_numpy.sh [RUNS] [SEED] [FEDRL_BINARY]   (RUNS: runs of each, default 3;
# SEED: both runs' seed, default 1. How long a run takes depends on how soon it learns: an agent
# that has not learned plays all 100 steps of an episode, so compare seeds on which both learn.)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
seed=${2:-1}
fedrl=${3:-./build/fedrl}
python=/usr/bin/python3 # the system Python, which has NumPy
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fedrl_cmd="$fedrl run scenarios/paper/gridworld-fedrl.toml --seed $seed --out $work/run --quiet"
numpy_cmd="$python tools/numpy_reference.py --seed $seed"

echo "numpy reference (one run, for its learning):"
$numpy_cmd | sed 's/^/  /'
echo "fedrl (one run):"
$fedrl_cmd >/dev/null
sed -n 's/.*"\(win_ratio\|train_win_ratio\)": \([0-9.]*\).*/  \1 \2/p' "$work/run/summary.json" | head -2
echo "uptime: $(uptime)"

if command -v hyperfine >/dev/null; then
  hyperfine --runs "$runs" --export-json "$work/h.json" -n fedrl "$fedrl_cmd" \
    -n numpy "$numpy_cmd" >&2
  read -r tf tn < <($python -c "import json,sys; r=json.load(open(sys.argv[1]))['results']; \
print(r[0]['mean'], r[1]['mean'])" "$work/h.json")
else
  mean_of() {  # mean wall time of $runs runs of the command
    local total=0 t0 t1
    for ((i = 0; i < runs; ++i)); do
      t0=$(date +%s.%N)
      eval "$1" >/dev/null
      t1=$(date +%s.%N)
      total=$(echo "$total + $t1 - $t0" | bc -l)
    done
    echo "$total / $runs" | bc -l
  }
  tf=$(mean_of "$fedrl_cmd")
  tn=$(mean_of "$numpy_cmd")
fi
printf 'fedrl %.4f s, numpy reference %.2f s (mean of %d runs each): fedrl is %.0fx faster\n' \
  "$tf" "$tn" "$runs" "$(echo "$tn / $tf" | bc -l)"
echo "uptime: $(uptime)"
