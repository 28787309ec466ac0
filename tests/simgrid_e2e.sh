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
small=tests/golden/small.toml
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
[[ -x $work/prefix/bin/fedrl && -f $work/prefix/lib/fedrl/libfedrl_simgrid.so && -f $work/prefix/share/fedrl/scenarios/gridworld/mazes/maze00.txt ]] && ok || bad "install layout"
(cd "$work" && FEDRL_DATA= "$work/prefix/bin/fedrl" run "$work/prefix/share/fedrl/scenarios/examples/contention-simgrid.toml" --set run.episodes=5 --set run.eval_episodes=2 --out "$work/inst" --quiet >/dev/null 2>"$work/stderr") && ok || { bad "installed simgrid run"; cat "$work/stderr"; }
"$fedrl" run scenarios/examples/contention-simgrid.toml --set run.episodes=5 --set run.eval_episodes=2 --out "$work/tree" --quiet >/dev/null 2>&1
cmp -s <(grep '"fingerprint"' "$work/inst/summary.json") <(grep '"fingerprint"' "$work/tree/summary.json") && ok || bad "installed run: other fingerprint than the build tree's"

echo "simgrid e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
