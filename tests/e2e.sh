#!/usr/bin/env bash
# End-to-end tests of the fedrl binary: a good run, and each kind of bad input giving exit 2
# with its message and nothing written. Usage: e2e.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$1
src=$2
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
[[ $(head -1 "$work/good/episodes.csv") == "episode,agent,return,steps,win,progress,sim_time" ]] && ok || bad "episodes.csv header"
rows=$(($(wc -l <"$work/good/episodes.csv") - 1))
[[ $rows -eq 600 ]] && ok || bad "episodes.csv has $rows rows, expected 4 agents x 150 episodes"
grep -q "win ratio" "$work/stdout" && ok || bad "no summary table on stdout"

# Two runs give the same fingerprint; --seed changes it.
"$fedrl" run "$small" --out "$work/again" --quiet >/dev/null 2>&1
f1=$(grep '"fingerprint"' "$work/good/summary.json")
f2=$(grep '"fingerprint"' "$work/again/summary.json")
[[ "$f1" == "$f2" ]] && ok || bad "fingerprints differ between two runs"
"$fedrl" run "$small" --seed 99 --out "$work/seed99" --quiet >/dev/null 2>&1
f3=$(grep '"fingerprint"' "$work/seed99/summary.json")
[[ "$f1" != "$f3" ]] && ok || bad "--seed did not change the fingerprint"
grep -q '"seed": 99' "$work/seed99/summary.json" && ok || bad "--seed not in the resolved config"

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

# explain prints the reference.
"$fedrl" explain | grep -q "federation.n_agents (int, agents) = 12" && ok || bad "explain"

echo "e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
