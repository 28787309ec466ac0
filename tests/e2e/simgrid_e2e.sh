#!/usr/bin/env bash
# End-to-end tests of the simgrid network as a run-time module: the binary does not link SimGrid,
# a missing module is refused with exit 2, an installed fedrl finds its module and data.
# Usage: simgrid_e2e.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
build=$(dirname "$fedrl")
src=$(cd "$2" && pwd)
source "$(dirname "$0")/e2e_common.sh"
cd "$src" || exit 1
small=tests/data/golden/small.toml
sg=(--set network.model=simgrid --set run.episodes=20)

# Neither the binary nor anything it needs is SimGrid (or ns-3): only the module is.
if readelf -d "$fedrl" | grep NEEDED | grep -qi -e simgrid -e ns3; then bad "fedrl links SimGrid"; else ok; fi
readelf -d "$build/libfedrl_simgrid.so" | grep NEEDED | grep -q simgrid && ok || bad "the module does not link SimGrid"

# The module next to the binary is found; a run gives the same fingerprint as with it named.
"$fedrl" run "$small" "${sg[@]}" --out "$work/near" --quiet >/dev/null 2>"$work/stderr" && ok || { bad "simgrid run"; cat "$work/stderr"; }
FEDRL_SIMGRID_MODULE="$build/libfedrl_simgrid.so" "$fedrl" run "$small" "${sg[@]}" --out "$work/named" --quiet >/dev/null 2>&1
[[ -s $work/near/summary.json ]] && cmp -s <(grep '"fingerprint"' "$work/near/summary.json") <(grep '"fingerprint"' "$work/named/summary.json") && ok || bad "named module: other fingerprint"

# A missing module: exit 2, the places it looked, nothing written; a non-simgrid run is unaffected.
mkdir -p "$work/bin" && cp "$fedrl" "$work/bin/fedrl"
FEDRL_SIMGRID_MODULE= "$work/bin/fedrl" run "$small" "${sg[@]}" --out "$work/missing" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 2 ]] && grep -qF "network.model: expected the SimGrid module libfedrl_simgrid.so for \"simgrid\", found none (looked in: $work/bin/libfedrl_simgrid.so, $work/bin/../lib/fedrl/libfedrl_simgrid.so" "$work/stderr" && [[ ! -e $work/missing ]] && ok || { bad "missing module: exit $rc"; cat "$work/stderr"; }
FEDRL_SIMGRID_MODULE="$work/nothing.so" "$fedrl" run "$small" "${sg[@]}" --out "$work/missing" >/dev/null 2>"$work/stderr"
[[ $? -eq 2 ]] && grep -qF "(looked in: $work/nothing.so; set FEDRL_SIMGRID_MODULE to its path)" "$work/stderr" && [[ ! -e $work/missing ]] && ok || { bad "FEDRL_SIMGRID_MODULE to a missing file"; cat "$work/stderr"; }
"$work/bin/fedrl" run "$small" --set run.episodes=20 --out "$work/ideal" --quiet >/dev/null 2>&1 && ok || bad "an ideal run needs the module"

# An installed fedrl: PREFIX/bin/fedrl finds PREFIX/lib/fedrl/libfedrl_simgrid.so and the shipped
# data in PREFIX/share/fedrl, from anywhere.
if cmake --install "$build" --prefix "$work/prefix" >"$work/install.log" 2>&1; then ok; else bad "cmake --install"; cat "$work/install.log"; fi
[[ -x $work/prefix/bin/fedrl && -f $work/prefix/lib/fedrl/libfedrl_simgrid.so && -f $work/prefix/share/fedrl/envs/gridworld/mazes/maze00.txt ]] && ok || bad "install layout"
(cd "$work" && FEDRL_DATA= "$work/prefix/bin/fedrl" run "$work/prefix/share/fedrl/scenarios/examples/contention-simgrid.toml" --set run.episodes=5 --set run.eval_episodes=2 --out "$work/inst" --quiet >/dev/null 2>"$work/stderr") && ok || { bad "installed simgrid run"; cat "$work/stderr"; }
"$fedrl" run scenarios/examples/contention-simgrid.toml --set run.episodes=5 --set run.eval_episodes=2 --out "$work/tree" --quiet >/dev/null 2>&1
cmp -s <(grep '"fingerprint"' "$work/inst/summary.json") <(grep '"fingerprint"' "$work/tree/summary.json") && ok || bad "installed run: other fingerprint than the build tree's"

# A process holds one SimGrid engine: each simgrid run of a sweep runs in a worker process (fedrl
# itself), and so does a simgrid run's honest twin. --jobs 1 and --jobs 2 give the same
# results.csv, and each row is the single run's.
cat >"$work/sg-sweep.toml" <<TOML
scenario = "$src/$small"
seeds = [1, 2]
[set]
"network.model" = "simgrid"
"run.baseline" = true
"adversary.agents" = [0]
[grid]
"adversary.lambda" = [1.0, 3.0]
TOML
for j in 1 2; do
  "$fedrl" sweep "$work/sg-sweep.toml" --jobs $j --out "$work/sgsw-$j" --quiet >/dev/null 2>"$work/stderr" || { bad "simgrid sweep --jobs $j failed"; cat "$work/stderr"; }
done
[[ $(wc -l <"$work/sgsw-1/results.csv") -eq 5 ]] && cmp -s "$work/sgsw-1/results.csv" "$work/sgsw-2/results.csv" && ok || bad "simgrid sweep: results.csv differs between --jobs 1 and 2 (or lacks rows)"
col() { head -1 "$1" | tr ',' '\n' | grep -nx "$2" | cut -d: -f1; }
fp_col=$(col "$work/sgsw-1/results.csv" fingerprint)
bw_col=$(col "$work/sgsw-1/results.csv" baseline_win_ratio)
row=$(sed -n 5p "$work/sgsw-1/results.csv")  # lambda 3, seed 2
"$fedrl" run "$small" --set network.model=simgrid --set run.baseline=true --set "adversary.agents=[0]" --set adversary.lambda=3.0 --seed 2 --out "$work/sg-single" --quiet >/dev/null 2>"$work/stderr" || { bad "simgrid run with an honest twin failed"; cat "$work/stderr"; }
fp=$(fingerprint "$work/sg-single")
[[ -n $fp && $(echo "$row" | cut -d, -f"$fp_col") == "$fp" ]] && ok || bad "simgrid sweep row is not the single run ($fp)"
# The twin really ran: under sync rounds its win ratio does not depend on the network model.
"$fedrl" run "$small" --set run.baseline=true --set "adversary.agents=[0]" --set adversary.lambda=3.0 --seed 2 --out "$work/id-single" --quiet >/dev/null 2>&1
b1=$(grep '"baseline_win_ratio"' "$work/sg-single/summary.json")
b2=$(grep '"baseline_win_ratio"' "$work/id-single/summary.json")
[[ -n $b1 && "$b1" == "$b2" ]] && ok || bad "simgrid twin: baseline $b1, ideal twin $b2"
[[ -n $(echo "$row" | cut -d, -f"$bw_col") ]] && ok || bad "simgrid sweep row has no baseline win ratio"

# Platform files: what SimGrid would abort on, or fedrl does not model, is refused at load time with
# exit 2, naming the file (and line), the host or link and what is wrong; nothing is written.
cat >"$work/plat.toml" <<TOML
[run]
episodes = 3
eval_episodes = 0
[federation]
n_agents = 2
[network]
model = "simgrid"
server_host = "server"
hosts = ["h1", "h2"]
TOML
plat_error() {  # plat_error FILE EXPECTED_STDERR_SUBSTRING
  local p=$src/tests/data/platforms/$1
  timeout 60 "$fedrl" run "$work/plat.toml" --set network.platform="$p" --out "$work/plat-out" >/dev/null 2>"$work/stderr"
  local rc=$?
  if [[ $rc -eq 2 ]] && grep -qF -- "network.platform: $p$2" "$work/stderr" && [[ ! -e $work/plat-out ]]; then ok; else
    bad "platform $1: exit $rc"; cat "$work/stderr"; fi
}
plat_error no-route.xml ': expected a route from every agent'"'"'s host to the server'"'"'s and back, found none from "h2" to "server" (agent 1)'
plat_error empty-zone.xml ': expected routes between the server and the agents'"'"' hosts, found host "server" in zone "world" with routing="None"'
plat_error dup-link.xml ':10: expected distinct link ids, found link "l1" a second time (first at line 9)'
plat_error zero-bandwidth.xml ':10: expected links of bandwidth > 0, found link "l2" of bandwidth 0 on the route from "h2" to "server" (agent 1)'
plat_error host-profile.xml ':18: host "h2" has a state profile: fedrl does not model host failures'
plat_error link-profile.xml ':10: link "l2" on the route from "h2" to "server" (agent 1) has a state profile'
plat_error link-trace.xml ':19: link "l2" has a state profile (trace_connect LINK_AVAIL)'
plat_error negative-latency.xml ':10: expected links of latency >= 0, found link "l2" of latency -0.005 s on the route from "h2" to "server" (agent 1)'
# An empty <zone> is not valid XML for SimGrid's parser: exit 2 with its file and line.
timeout 60 "$fedrl" run "$work/plat.toml" --set network.platform="$src/tests/data/platforms/empty-subzone.xml" --out "$work/plat-out" >/dev/null 2>"$work/stderr"
[[ $? -eq 2 ]] && grep -qF "network.platform: expected a SimGrid platform file, found $src/tests/data/platforms/empty-subzone.xml (Parse error at $src/tests/data/platforms/empty-subzone.xml:10" "$work/stderr" && [[ ! -e $work/plat-out ]] && ok || { bad "platform empty-subzone.xml"; cat "$work/stderr"; }
# A <config> is honoured except for the settings the model fixes: those are overridden, with a warning.
"$fedrl" run "$work/plat.toml" --set network.platform="$src/tests/data/platforms/config.xml" --out "$work/plat-cfg" --quiet >/dev/null 2>"$work/stderr"
[[ $? -eq 0 ]] && grep -qF "fedrl: warning: $src/tests/data/platforms/config.xml:6: <config> network/model = \"LV08\" is overridden by the simgrid model's CM02" "$work/stderr" && ok || { bad "platform config"; cat "$work/stderr"; }

# Orphans: after kill -9 of a simgrid sweep's parent, its worker processes (one per run) and the
# workers of their honest twins end too (each dies with the thread that started it). The runs are
# long (about 2 s) so that a twin lives long enough to be seen by polling every 0.1 s.
cat >"$work/orphan.toml" <<TOML
scenario = "$src/$small"
seeds = 8
[set]
"network.model" = "simgrid"
"run.baseline" = true
"run.episodes" = 5000
TOML
"$fedrl" sweep "$work/orphan.toml" --jobs 2 --quiet --out "$work/orphan" >/dev/null 2>&1 &
parent=$!
kids="" twins=""
for _ in $(seq 200); do  # until a worker has started its twin (or 20 s)
  kids=$(pgrep -P "$parent" | tr '\n' ' ')
  twins=""
  for k in $kids; do twins="$twins $(pgrep -P "$k" | tr '\n' ' ')"; done
  [[ -n ${twins// /} ]] && break
  sleep 0.1
done
kill -9 "$parent"
wait "$parent" 2>/dev/null
running() {  # the processes of $kids $twins still running (a zombie has ended)
  local p st out=""
  for p in $kids $twins; do
    st=$(ps -o stat= -p "$p" 2>/dev/null)
    [[ -n $st && $st != Z* ]] && out="$out $p"
  done
  echo "$out"
}
for _ in $(seq 50); do  # SIGKILL is sent at once; allow a loaded machine 5 s to deliver it
  alive=$(running)
  [[ -z ${alive// /} ]] && break
  sleep 0.1
done
if [[ -n $kids && -n ${twins// /} && -z ${alive// /} ]]; then ok; else
  bad "kill -9 of a sweep: workers ($kids), twins ($twins), still running: ($alive)"
  for p in $alive; do kill -9 "$p" 2>/dev/null; done
fi

echo "simgrid e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
