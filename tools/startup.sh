#!/usr/bin/env bash
# Start-up cost of the fedrl binary: whole-process wall time of `fedrl run` on a 1-episode
# GridWorld scenario (no evaluation) and of `fedrl explain`, with hyperfine if installed, else a
# timing loop. Prints milliseconds per process. Usage: tools/startup.sh [FEDRL_BINARY] [RUNS]
set -euo pipefail
fedrl=${1:-./build/fedrl}
runs=${2:-50}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
printf '[run]\nepisodes = 1\neval_episodes = 0\n' >"$work/one.toml"
run=("$fedrl" run "$work/one.toml" --out "$work/out" --quiet)
explain=("$fedrl" explain)
if command -v hyperfine >/dev/null; then
  hyperfine -N --warmup 5 --runs "$runs" --export-json "$work/h.json" "${run[*]}" "${explain[*]}" >/dev/null
  /usr/bin/python3 - "$work/h.json" <<'PY'
import json, sys
for r in json.load(open(sys.argv[1]))["results"]:
    print(f"{r['command'].split()[1]:8s} mean {1e3 * r['mean']:6.1f} ms  min {1e3 * r['min']:6.1f} ms"
          f"  (user {1e3 * r['user']:.1f} ms, system {1e3 * r['system']:.1f} ms)")
PY
else
  for what in run explain; do
    declare -n cmd=$what
    "${cmd[@]}" >/dev/null
    t0=$(date +%s%N)
    for ((i = 0; i < runs; i++)); do "${cmd[@]}" >/dev/null; done
    t1=$(date +%s%N)
    printf '%-8s mean %6.1f ms (timing loop, %d runs)\n' "$what" "$(((t1 - t0) / runs / 10000))e-2" "$runs"
  done
fi
