#!/usr/bin/env bash
# End-to-end tests of the fedrl binary: a good run, and each kind of bad input giving exit 2
# with its message and nothing written. Usage: e2e.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$1
src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# expect_error NAME EXPECTED_STDERR_SUBSTRING ARGS...: exit 2, message, no output directory.
expect_error() {
  local name=$1 want=$2
  shift 2
  local out="$work/out-$name"
  "$fedrl" "$@" --out "$out" >"$work/stdout" 2>"$work/stderr"
  local rc=$?
  if [[ $rc -ne 2 ]]; then bad "$name: exit $rc, expected 2"; return; fi
  if ! grep -qF -- "$want" "$work/stderr"; then
    bad "$name: stderr lacks '$want':"; cat "$work/stderr"; return
  fi
  if [[ -e $out ]]; then bad "$name: wrote $out"; return; fi
  ok
}

cd "$src" || exit 1
small=tests/golden/small.toml

# A good run writes both outputs and prints the summary table.
"$fedrl" run "$small" --out "$work/good" >"$work/stdout" 2>"$work/stderr"
rc=$?
if [[ $rc -eq 0 && -s $work/good/summary.json && -s $work/good/episodes.csv ]]; then ok; else
  bad "good run: exit $rc"; cat "$work/stderr"; fi
grep -q '"fingerprint": "[0-9a-f]\{32\}"' "$work/good/summary.json" && ok || bad "summary has no fingerprint"
grep -q '"win_ratio"' "$work/good/summary.json" && ok || bad "summary has no win_ratio"
grep -q '"n_agents": 4' "$work/good/summary.json" && ok || bad "summary lacks the resolved config"
[[ $(head -1 "$work/good/episodes.csv") == "episode,agent,return,steps,win,progress,sim_time,interval" ]] && ok || bad "episodes.csv header"
rows=$(($(wc -l <"$work/good/episodes.csv") - 1))
[[ $rows -eq 600 ]] && ok || bad "episodes.csv has $rows rows, expected 4 agents x 150 episodes"
grep -q "win ratio" "$work/stdout" && ok || bad "no summary table on stdout"
[[ $(head -1 "$work/good/consensus.csv") == "round,sim_time,norm,std" && $(wc -l <"$work/good/consensus.csv") -eq 151 ]] && ok || bad "consensus.csv: one row per round expected"

# Two runs give the same fingerprint; --seed changes it.
"$fedrl" run "$small" --out "$work/again" --quiet >/dev/null 2>&1
f1=$(grep '"fingerprint"' "$work/good/summary.json")
f2=$(grep '"fingerprint"' "$work/again/summary.json")
[[ "$f1" == "$f2" ]] && ok || bad "fingerprints differ between two runs"
"$fedrl" run "$small" --seed 99 --out "$work/seed99" --quiet >/dev/null 2>&1
f3=$(grep '"fingerprint"' "$work/seed99/summary.json")
[[ "$f1" != "$f3" ]] && ok || bad "--seed did not change the fingerprint"
grep -q '"seed": 99' "$work/seed99/summary.json" && ok || bad "--seed not in the resolved config"

# run.events writes the ordered event trace; the first events are the agents' first episodes.
"$fedrl" run "$small" --set run.events=true --set run.episodes=3 --out "$work/ev" --quiet >/dev/null 2>&1
[[ $(head -1 "$work/ev/events.csv") == "time_ns,kind,entity,a,b" ]] && ok || bad "events.csv header"
[[ $(sed -n 2p "$work/ev/events.csv") == "0,episode_begin,0,1,0" ]] && ok || bad "events.csv first event: $(sed -n 2p "$work/ev/events.csv")"
awk -F, 'NR>2 && $1<prev {exit 1} {prev=$1}' "$work/ev/events.csv" && ok || bad "events.csv not in time order"

# --set reaches the resolved config.
"$fedrl" run "$small" --set run.episodes=5 --out "$work/set" --quiet >/dev/null 2>&1
grep -q '"episodes": 5' "$work/set/summary.json" && ok || bad "--set not applied"

# Bad input: exit 2, a precise message, nothing written.
cat >"$work/unknown.toml" <<'T'
[federation]
n_agent = 4
T
expect_error unknown-key "unknown.toml:2: federation.n_agent: expected a declared key (did you mean 'federation.n_agents'?)" run "$work/unknown.toml"
printf '[federation]\nn_agents = 1\n' >"$work/few.toml"
expect_error few-agents "few.toml:2: federation.n_agents: expected an integer in [2, 100000], found 1" run "$work/few.toml"
printf '[timing]\nstep_time = -1.0\n' >"$work/neg.toml"
expect_error negative-time "neg.toml:2: timing.step_time: expected a number or an array of numbers >= 0, found -1.0" run "$work/neg.toml"
printf '[learner]\nlr = nan\n' >"$work/nan.toml"
expect_error non-finite "nan.toml:2: learner.lr: expected a finite number >= 0, found nan" run "$work/nan.toml"
printf '[learner]\ngamma = "high"\n' >"$work/type.toml"
expect_error wrong-type "type.toml:2: learner.gamma: expected a finite number in [0, 1], found \"high\" (a string)" run "$work/type.toml"
printf '[run\nseed = 1\n' >"$work/syntax.toml"
expect_error syntax "syntax.toml:1: TOML syntax error" run "$work/syntax.toml"
printf '[adversary]\nagents = [12]\n' >"$work/adv.toml"
expect_error adversary-index "adv.toml:2: adversary.agents: expected agent indices in [0, 11], found 12" run "$work/adv.toml"
expect_error set-range "--set: federation.n_agents: expected an integer in [2, 100000], found 0" run "$small" --set federation.n_agents=0
expect_error set-unknown "--set: run.sede: expected a declared key (did you mean 'run.seed'?)" run "$small" --set run.sede=3
expect_error missing-file "nosuch.toml: cannot open the scenario file" run "$work/nosuch.toml"
{ echo '# bad maze'; for i in 1 2 3 4 5 6 7 8 9; do echo '..........'; done; echo 'S........?'; } >"$work/bad_maze.txt"
printf '[federation]\nn_agents = 2\n[env]\nmazes = ["bad_maze.txt"]\n' >"$work/maze.toml"
expect_error bad-maze "bad_maze.txt:11: expected a cell character '.', 'X', 'S' or 'G' (column 10), found '?'" run "$work/maze.toml"
expect_error bad-option "unknown option --frobnicate" run "$small" --frobnicate
# A defense that cannot work with the scenario's rounds (small.toml has 4 agents).
expect_error defense-c "--set: defense.f: expected defense.f at most 1 for defense.aggregator = \"trimmed_mean\" with federation.n_agents = 4 and defense.scope = \"others\" (c = n_agents - 1 = 3 inputs per reply), found defense.f = 2" run "$small" --set defense.aggregator=trimmed_mean --set defense.f=2
printf '[federation]\nn_agents = 4\n[defense]\naggregator = "krum"\n' >"$work/krum.toml"
expect_error defense-krum "krum.toml:4: defense.aggregator: expected defense.f at most 0 for defense.aggregator = \"krum\"" run "$work/krum.toml"
# An attack that needs the honest updates of the round, without that knowledge.
expect_error alie-own "--set: adversary.attack: expected adversary.knowledge = \"omniscient\" with adversary.attack = \"alie\"" run "$small" --set adversary.attack=alie

# Sweeps: the same results for any --jobs; resumable; bad sweep input gives exit 2.
sweep=tests/golden/sweep-small.toml
"$fedrl" sweep "$sweep" --jobs 1 --out "$work/sw1" --quiet >/dev/null 2>&1 && ok || bad "sweep --jobs 1"
"$fedrl" sweep "$sweep" --jobs 2 --out "$work/sw2" --quiet >/dev/null 2>&1 && ok || bad "sweep --jobs 2"
cmp -s "$work/sw1/results.csv" "$work/sw2/results.csv" && ok || bad "results.csv differs between --jobs 1 and 2"
cmp -s "$work/sw1/aggregate.csv" "$work/sw2/aggregate.csv" && ok || bad "aggregate.csv differs between --jobs 1 and 2"
[[ $(wc -l <"$work/sw1/results.csv") -eq 5 ]] && ok || bad "results.csv should have 4 runs"
head -1 "$work/sw1/results.csv" | grep -q '^run,config,label,adversary.attack,seed,win_ratio,' && ok || bad "results.csv header"
grep -q ',p_sa_mean,p_sa_std' "$work/sw1/aggregate.csv" && ok || bad "aggregate.csv lacks p_sa mean/std"
# Rerunning reuses every finished run; removing one run reruns only that one.
"$fedrl" sweep "$sweep" --out "$work/sw1" 2>"$work/stderr" >/dev/null
grep -q '0 to run, 4 reused' "$work/stderr" && ok || bad "rerun did not reuse finished runs"
rm "$work/sw1/runs/c001/seed-2/row.csv"
"$fedrl" sweep "$sweep" --out "$work/sw1" 2>"$work/stderr" >/dev/null
grep -q '1 to run, 3 reused' "$work/stderr" && ok || bad "a missing run was not rerun alone"
cmp -s "$work/sw1/results.csv" "$work/sw2/results.csv" && ok || bad "results changed after resuming"
# A sweep killed mid-way leaves complete rows only, and a rerun completes it.
"$fedrl" sweep "$sweep" --jobs 1 --out "$work/sw3" --quiet >/dev/null 2>&1 &
pid=$!
sleep 0.3
kill -9 $pid 2>/dev/null
wait $pid 2>/dev/null
if [[ -f $work/sw3/results.csv ]]; then
  awk -F, 'NR==1{n=NF} NF!=n{bad=1} END{exit bad}' "$work/sw3/results.csv" && ok || bad "killed sweep left a broken row"
else ok; fi
"$fedrl" sweep "$sweep" --out "$work/sw3" --quiet >/dev/null 2>&1
cmp -s "$work/sw3/results.csv" "$work/sw2/results.csv" && ok || bad "resumed sweep differs"
printf 'scenario = "%s/tests/golden/small.toml"\n[grid]\n"adversary.lamda" = [1, 2]\n' "$src" >"$work/badsweep.toml"
"$fedrl" sweep "$work/badsweep.toml" --out "$work/badsw" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 2 ]] && grep -q "badsweep.toml:3: adversary.lamda: expected a declared key (did you mean 'adversary.lambda'?)" "$work/stderr" && [[ ! -e $work/badsw ]] && ok || { bad "bad sweep key: exit $rc"; cat "$work/stderr"; }
printf 'scenario = "%s/tests/golden/small.toml"\n[grid]\n"federation.n_agents" = [1, 2]\n' "$src" >"$work/badsweep2.toml"
"$fedrl" sweep "$work/badsweep2.toml" --out "$work/badsw" >/dev/null 2>"$work/stderr"
[[ $? -eq 2 ]] && grep -q "badsweep2.toml:3: federation.n_agents: expected an integer in \[2, 100000\], found 1" "$work/stderr" && ok || { bad "bad sweep value"; cat "$work/stderr"; }

# Under sync rounds the three network models give the same learning (params_fingerprint) and
# different clocks. (The simgrid model runs in its own process: one SimGrid engine each.)
for m in ideal analytic simgrid; do
  "$fedrl" run "$small" --set network.model=$m --set run.episodes=30 --out "$work/net-$m" --quiet >/dev/null 2>&1 || bad "network $m run failed"
done
p1=$(grep '"params_fingerprint"' "$work/net-ideal/summary.json")
p2=$(grep '"params_fingerprint"' "$work/net-analytic/summary.json")
p3=$(grep '"params_fingerprint"' "$work/net-simgrid/summary.json")
[[ -n "$p1" && "$p1" == "$p2" && "$p2" == "$p3" ]] && ok || bad "params_fingerprint differs between network models under sync"
t1=$(grep '"sim_time_seconds"' "$work/net-ideal/summary.json")
t2=$(grep '"sim_time_seconds"' "$work/net-analytic/summary.json")
[[ "$t1" != "$t2" ]] && ok || bad "the analytic network did not change the clock"

# The README's scenario reference is exactly what fedrl explain --markdown prints.
missing=0
while IFS= read -r row; do
  grep -qxF -- "$row" README.md || { missing=1; echo "README lacks: $row"; }
done < <("$fedrl" explain --markdown)
[[ $missing -eq 0 ]] && ok || bad "README scenario reference is out of date (fedrl explain --markdown)"

# explain prints the reference and every registered component.
"$fedrl" explain | grep -q "federation.n_agents (int, agents) = 12" && ok || bad "explain"
for name in fedrl coma mean median trimmed_mean krum multi_krum geometric_median centered_clipping norm_clipping ipm alie min_max min_sum sign_flip noise random_action reward_flip; do
  "$fedrl" explain | grep -q "^  $name: " || { bad "explain lacks $name"; continue; }
  ok
done
# A robust aggregator runs and reports its fallbacks; an omniscient attack runs.
"$fedrl" run "$small" --set defense.aggregator=krum --set defense.f=0 --set adversary.attack=alie --set adversary.knowledge=omniscient --out "$work/krum" --quiet >/dev/null 2>&1 && grep -q '"fallback_replies": 0' "$work/krum/summary.json" && ok || bad "krum + alie run"

echo "e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
