#!/usr/bin/env bash
# End-to-end tests of the fedrl binary: a good run, and each kind of bad input giving exit 2
# with its message and nothing written. Usage: e2e.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$1
src=$(cd "$2" && pwd)
source "$(dirname "$0")/e2e_common.sh"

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
small=tests/data/golden/small.toml

# A good run writes both outputs and prints the summary table.
"$fedrl" run "$small" --out "$work/good" >"$work/stdout" 2>"$work/stderr"
rc=$?
if [[ $rc -eq 0 && -s $work/good/summary.json && -s $work/good/episodes.csv ]]; then ok; else
  bad "good run: exit $rc"; cat "$work/stderr"; fi
grep -q '"fingerprint": "[0-9a-f]\{32\}"' "$work/good/summary.json" && ok || bad "summary has no fingerprint"
grep -q '"win_ratio"' "$work/good/summary.json" && ok || bad "summary has no win_ratio"
grep -q '"n_agents": 4' "$work/good/summary.json" && ok || bad "summary lacks the resolved config"
[[ $(head -1 "$work/good/episodes.csv") == "episode,agent,return,steps,win,progress,sim_time,interval,trajectories" ]] && ok || bad "episodes.csv header"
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
printf '[federation]\nn_agents = 0\n' >"$work/few.toml"
expect_error few-agents "few.toml:2: federation.n_agents: expected an integer in [1, 100000], found 0" run "$work/few.toml"
printf '[timing]\nstep_time = -1.0\n' >"$work/neg.toml"
expect_error negative-time "neg.toml:2: timing.step_time: expected a number or an array of numbers in [0, 9223372036], found -1.0" run "$work/neg.toml"
printf '[learner]\nlr = nan\n' >"$work/nan.toml"
expect_error non-finite "nan.toml:2: learner.lr: expected a finite number >= 0, found nan" run "$work/nan.toml"
printf '[learner]\ngamma = "high"\n' >"$work/type.toml"
expect_error wrong-type "type.toml:2: learner.gamma: expected a finite number in [0, 1], found \"high\" (a string)" run "$work/type.toml"
printf '[run\nseed = 1\n' >"$work/syntax.toml"
expect_error syntax "syntax.toml:1: TOML syntax error" run "$work/syntax.toml"
printf '[adversary]\nagents = [12]\n' >"$work/adv.toml"
expect_error adversary-index "adv.toml:2: adversary.agents: expected agent indices in [0, 11], found 12" run "$work/adv.toml"
expect_error set-range "--set: federation.n_agents: expected an integer in [1, 100000], found 0" run "$small" --set federation.n_agents=0
expect_error set-unknown "--set: run.sede: expected a declared key (did you mean 'run.seed'?)" run "$small" --set run.sede=3
expect_error missing-file "nosuch.toml: expected a scenario file (a readable regular file), found nothing (no such file or directory)" run "$work/nosuch.toml"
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

# The command line: one error style for every command (exit 2, "fedrl: MESSAGE", then a hint to
# the command's --help, nothing on stdout, nothing written), --help everywhere, --version.
expect_usage() {  # NAME MESSAGE HINT_COMMAND ARGS...
  local name=$1 want=$2 hint=$3
  shift 3
  (cd "$work" && "$fedrl" "$@" >"$work/stdout" 2>"$work/stderr")
  local rc=$?
  local hint_line="Try 'fedrl ${hint:+$hint }--help' for more information."
  if [[ $rc -ne 2 ]]; then bad "$name: exit $rc, expected 2"; cat "$work/stderr"; return; fi
  if [[ $(sed -n 1p "$work/stderr") != "fedrl: $want" || $(sed -n 2p "$work/stderr") != "$hint_line" ||
        $(wc -l <"$work/stderr") -ne 2 || -s $work/stdout ]]; then
    bad "$name: expected 'fedrl: $want' and '$hint_line', got:"; cat "$work/stderr" "$work/stdout"; return
  fi
  if [[ -e $work/runs || -e $work/report ]]; then bad "$name: wrote output"; rm -rf "$work/runs" "$work/report"; return; fi
  ok
}
sm=$src/$small
sw=$src/tests/data/golden/sweep-small.toml
expect_usage run-unknown-option "unknown option --frobnicate" run run "$sm" --frobnicate
expect_usage run-missing-value "--out needs a directory" run run "$sm" --out
expect_usage run-missing-set "--set needs key=value" run run "$sm" --set
expect_usage run-bad-seed '--seed: expected an integer >= 0, found "12x"' run run "$sm" --seed 12x
expect_usage run-negative-seed '--seed: expected an integer >= 0, found "-1"' run run "$sm" --seed=-1
expect_usage run-no-file "run needs a scenario file" run run --quiet
expect_usage run-two-files "more than one scenario given ($sm, $sm)" run run "$sm" "$sm"
expect_usage run-flag-value "--quiet takes no value" run run "$sm" --quiet=yes
expect_usage run-twice "--out given more than once" run run "$sm" --out a --out b
expect_usage run-no-abbreviation "unknown option --qui" run run "$sm" --qui
expect_usage run-bad-jobs '--jobs: expected an integer in [1, 256], found "0"' run run "$sm" --jobs 0
expect_usage sweep-unknown-option "unknown option --frobnicate" sweep sweep "$sw" --frobnicate
expect_usage sweep-missing-value "--jobs needs a number" sweep sweep "$sw" --jobs
expect_usage sweep-bad-jobs '--jobs: expected an integer in [1, 256], found "0"' sweep sweep "$sw" --jobs 0
expect_usage sweep-jobs-word '--jobs: expected an integer in [1, 256], found "two"' sweep sweep "$sw" --jobs=two
expect_usage sweep-no-file "sweep needs a sweep file" sweep sweep
expect_usage sweep-two-files "more than one sweep file given ($sw, $sw)" sweep sweep "$sw" "$sw"
shard_expected='--shard: expected I/N, integers with 0 <= I < N <= 1000000, found'
expect_usage sweep-shard-past "$shard_expected \"3/3\"" sweep sweep "$sw" --shard 3/3
expect_usage sweep-shard-no-n "$shard_expected \"1\"" sweep sweep "$sw" --shard 1
expect_usage sweep-shard-negative "$shard_expected \"-1/2\"" sweep sweep "$sw" --shard=-1/2
expect_usage sweep-shard-zero "$shard_expected \"0/0\"" sweep sweep "$sw" --shard 0/0
expect_usage sweep-shard-word "$shard_expected \"1/three\"" sweep sweep "$sw" --shard 1/three
expect_usage sweep-shard-missing "--shard needs I/N" sweep sweep "$sw" --shard
expect_usage sweep-merge-list "--merge and --list exclude each other" sweep sweep "$sw" --merge --list
expect_usage sweep-merge-shard "--merge writes the whole sweep's tables: no --shard with it" sweep sweep "$sw" --merge --shard 0/2
expect_usage report-unknown-option "unknown option --frobnicate" report report "$work" --frobnicate
expect_usage report-missing-value "--out needs a directory" report report "$work" --out
expect_usage report-no-dir "report needs run or sweep directories" report report
expect_usage explain-unknown-option "unknown option --frobnicate" explain explain --frobnicate
expect_usage explain-argument "unexpected argument 'keys'" explain explain keys
expect_usage bench-unknown-option "unknown option --frobnicate" bench bench --frobnicate
expect_usage bench-argument "unexpected argument 'quick'" bench bench quick
expect_usage unknown-command "unknown command 'frobnicate'" "" frobnicate
expect_usage fedrl-unknown-option "unknown option --frobnicate" "" --frobnicate
expect_usage help-unknown-command "unknown command 'frobnicate'" "" help frobnicate
# --help: usage and every option, on stdout, exit 0, for fedrl and every command.
"$fedrl" --help >"$work/stdout" 2>&1 && grep -q '^usage: fedrl COMMAND' "$work/stdout" &&
  for c in run sweep report explain bench; do grep -q "^  fedrl $c" "$work/stdout" || exit 1; done &&
  grep -q -- '--version' "$work/stdout" && ok || bad "fedrl --help"
help_lists() {  # COMMAND OPTION...: fedrl COMMAND --help (and fedrl help COMMAND) list the options
  local c=$1
  shift
  for form in "$c --help" "$c -h" "help $c"; do
    # shellcheck disable=SC2086
    "$fedrl" $form >"$work/stdout" 2>"$work/stderr" || { bad "fedrl $form: exit $?"; return; }
    grep -q "^usage: fedrl $c" "$work/stdout" || { bad "fedrl $form: no usage line"; return; }
    for o in "$@"; do grep -qw -- "$o" "$work/stdout" || { bad "fedrl $form lacks $o"; return; }; done
  done
  ok
}
help_lists run --set --seed --out --jobs --quiet --help
help_lists sweep --jobs --shard --merge --list --out --quiet --help
help_lists report --out --help
help_lists explain --markdown --help
help_lists bench --quick --help
# --help wins over a missing argument; --version prints the CMake project version.
"$fedrl" run --help >/dev/null 2>&1 && ok || bad "run --help without a scenario"
want_version=$(sed -n 's/^project(fedrl VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
[[ -n $want_version && $("$fedrl" --version) == "fedrl $want_version (fingerprint epoch "[0-9]*")" ]] && ok || bad "fedrl --version: $("$fedrl" --version)"
grep -q "\"fedrl_version\": \"$want_version\"" "$work/good/summary.json" && ok || bad "summary.json fedrl_version"
# --set key=value and --set=key=value, repeatable; --seed wins over --set run.seed.
"$fedrl" run "$small" --set=run.episodes=4 --set run.eval_episodes=2 --set run.seed=5 --seed 7 \
  --out "$work/sets" --quiet >/dev/null 2>&1
grep -q '"episodes": 4,' "$work/sets/summary.json" && grep -q '"eval_episodes": 2,' "$work/sets/summary.json" &&
  grep -q '"seed": 7,' "$work/sets/summary.json" && ok || bad "--set=key=value, --set key=value, --seed"

# Sweeps: the same results for any --jobs; resumable; bad sweep input gives exit 2.
sweep=tests/data/golden/sweep-small.toml
"$fedrl" sweep "$sweep" --jobs 1 --out "$work/sw1" --quiet >/dev/null 2>&1 && ok || bad "sweep --jobs 1"
"$fedrl" sweep "$sweep" --jobs 2 --out "$work/sw2" --quiet >/dev/null 2>&1 && ok || bad "sweep --jobs 2"
cmp -s "$work/sw1/results.csv" "$work/sw2/results.csv" && ok || bad "results.csv differs between --jobs 1 and 2"
cmp -s "$work/sw1/aggregate.csv" "$work/sw2/aggregate.csv" && ok || bad "aggregate.csv differs between --jobs 1 and 2"
[[ $(wc -l <"$work/sw1/results.csv") -eq 5 ]] && ok || bad "results.csv should have 4 runs"
head -1 "$work/sw1/results.csv" | grep -q '^run,config,label,adversary.attack,seed,win_ratio,' && ok || bad "results.csv header"
grep -q ',p_sa_mean,p_sa_std,p_sa_n,p_sa_ci95' "$work/sw1/aggregate.csv" && ok || bad "aggregate.csv lacks p_sa mean/std/n/ci95"
# Rerunning reuses every finished run; removing one run reruns only that one.
"$fedrl" sweep "$sweep" --out "$work/sw1" 2>"$work/stderr" >/dev/null
grep -q '0 to run, 4 reused' "$work/stderr" && ok || bad "rerun did not reuse finished runs"
rm "$work/sw1/runs/c001/seed-2/row.csv"
"$fedrl" sweep "$sweep" --out "$work/sw1" 2>"$work/stderr" >/dev/null
grep -q '1 to run, 3 reused' "$work/stderr" && ok || bad "a missing run was not rerun alone"
cmp -s "$work/sw1/results.csv" "$work/sw2/results.csv" && ok || bad "results changed after resuming"
# A sweep killed mid-way leaves complete rows only, and a rerun completes it. It is killed
# (SIGKILL) once 1, then 2, then 3 of its 4 runs have finished: row.csv files are counted before
# the kill (the point was reached) and after it (fewer than 4: the last run had not finished).
# Every row.csv, and results.csv (rewritten as runs finish), holds complete rows only.
# Its runs are long enough (3000 episodes, a few tenths of a second) for the 10 ms polling.
printf 'scenario = "%s/tests/data/golden/small.toml"\nseeds = [1, 2]\n[set]\n"run.episodes" = 3000\n[grid]\n"adversary.attack" = ["adaming", "random"]\n' "$src" >"$work/slow.toml"
"$fedrl" sweep "$work/slow.toml" --jobs 2 --out "$work/slow" --quiet >/dev/null 2>&1 || bad "slow sweep"
for k in 1 2 3; do
  d=$work/sw3-$k
  "$fedrl" sweep "$work/slow.toml" --jobs 1 --out "$d" --quiet >/dev/null 2>&1 &
  pid=$!
  for ((t = 0; t < 12000; t++)); do # at most 2 minutes
    [[ $(find "$d/runs" -name row.csv 2>/dev/null | wc -l) -ge $k ]] && break
    kill -0 $pid 2>/dev/null || break
    sleep 0.01
  done
  kill -9 $pid 2>/dev/null
  wait $pid 2>/dev/null
  n=$(find "$d/runs" -name row.csv 2>/dev/null | wc -l)
  if [[ $n -lt $k || $n -ge 4 ]]; then
    bad "sweep killed after $k finished runs: found $n row.csv files"
    continue
  fi
  broken=0
  if [[ -e $d/results.csv ]]; then
    awk -F, -v n="$n" 'NR==1{f=NF} NF!=f{b=1} END{exit b||NR>n+1}' "$d/results.csv" || { broken=1; cat "$d/results.csv"; }
  fi
  while read -r f; do
    awk -F, 'NR==1{n=NF} NR==2&&NF!=n{b=1} END{exit b||NR!=2}' "$f" || { broken=1; echo "broken: $f"; cat "$f"; }
  done < <(find "$d/runs" -name row.csv)
  [[ $broken -eq 0 ]] && ok || bad "sweep killed after $k finished runs left a broken row.csv"
  "$fedrl" sweep "$work/slow.toml" --out "$d" 2>"$work/stderr" >/dev/null
  grep -q "$((4 - n)) to run, $n reused" "$work/stderr" && ok || { bad "resume after a kill at $n runs"; cat "$work/stderr"; }
  cmp -s "$d/results.csv" "$work/slow/results.csv" && cmp -s "$d/aggregate.csv" "$work/slow/aggregate.csv" &&
    ok || bad "sweep resumed after a kill at $n runs differs"
done
# Shards: --shard I/N runs the runs whose index is I mod N and writes no table; --merge writes the
# tables of one machine's run once every run is there, and before that exits 3 naming the missing
# runs and writes nothing; --list says which runs are done. (tests/cluster_e2e.sh: the same under
# Slurm and GNU parallel.)
"$fedrl" sweep "$sweep" --list --out "$work/sh" >"$work/stdout" 2>"$work/stderr"
printf 'run\tconfig\tseed\tstate\tdir\tlabel\n0\t0\t1\tmissing\truns/c000/seed-1\tattack=adaming\n1\t0\t2\tmissing\truns/c000/seed-2\tattack=adaming\n2\t1\t1\tmissing\truns/c001/seed-1\tattack=random\n3\t1\t2\tmissing\truns/c001/seed-2\tattack=random\n' >"$work/want"
cmp -s "$work/stdout" "$work/want" && [[ ! -e $work/sh ]] && ok || { bad "--list of a sweep not run (or it wrote $work/sh)"; cat "$work/stdout" "$work/stderr"; }
"$fedrl" sweep "$sweep" --shard 1/3 --out "$work/sh" >"$work/stdout" 2>/dev/null || bad "--shard 1/3 failed"
grep -q "shard 1/3: 1 of 4 runs in $work/sh/runs (1 run now, 0 reused)" "$work/stdout" && ok || { bad "--shard 1/3 output"; cat "$work/stdout"; }
[[ -f $work/sh/runs/c000/seed-2/row.csv && $(find "$work/sh" -name row.csv | wc -l) -eq 1 ]] && ok || bad "--shard 1/3 ran other runs than run 1"
[[ ! -e $work/sh/results.csv && ! -e $work/sh/aggregate.csv ]] && ok || bad "a shard wrote the tables"
"$fedrl" sweep "$sweep" --list --shard 0/3 --out "$work/sh" >"$work/stdout"
[[ $(cut -f1,4 "$work/stdout" | tr '\t\n' ': ') == "run:state 0:missing 3:missing " ]] && ok || { bad "--list --shard 0/3"; cat "$work/stdout"; }
"$fedrl" sweep "$sweep" --shard 0/3 --out "$work/sh" --quiet >/dev/null 2>&1 || bad "--shard 0/3 failed"
"$fedrl" sweep "$sweep" --merge --out "$work/sh" >"$work/stdout" 2>"$work/stderr"
rc=$?
[[ $rc -eq 3 && ! -e $work/sh/results.csv && ! -e $work/sh/aggregate.csv && ! -s $work/stdout ]] &&
  grep -qx "fedrl sweep: $work/sh: 1 of 4 runs are not finished, no table written:" "$work/stderr" &&
  grep -qx "  run 2 (c001 seed 1, attack=random): no row.csv" "$work/stderr" && [[ $(grep -c '^  run ' "$work/stderr") -eq 1 ]] &&
  ok || { bad "--merge with run 2 missing: exit $rc"; cat "$work/stderr"; }
# A row.csv of another configuration (the sweep file changed since) is not a finished run: here
# run 3's row (configuration 1) in run 0's folder.
cp "$work/sh/runs/c000/seed-1/row.csv" "$work/row.keep"
cp "$work/sh/runs/c001/seed-2/row.csv" "$work/sh/runs/c000/seed-1/row.csv"
"$fedrl" sweep "$sweep" --merge --out "$work/sh" >/dev/null 2>"$work/stderr"
[[ $? -eq 3 ]] && grep -qx "  run 0 (c000 seed 1, attack=adaming): its row.csv is of another configuration (the sweep or a file it names changed)" "$work/stderr" &&
  "$fedrl" sweep "$sweep" --list --out "$work/sh" | grep -qxP '0\t0\t1\tstale\truns/c000/seed-1\tattack=adaming' && ok || { bad "a stale row.csv"; cat "$work/stderr"; }
# A row changed after its run (its config_hash here) is bad input for --merge: exit 2, its file.
cp "$work/row.keep" "$work/sh/runs/c000/seed-1/row.csv"
sed -i '2s/,[0-9a-f]\{32\},\([0-9a-f]\{32\}\)$/,00000000000000000000000000000000,\1/' "$work/sh/runs/c000/seed-1/row.csv"
"$fedrl" sweep "$sweep" --merge --out "$work/sh" >/dev/null 2>"$work/stderr"
[[ $? -eq 2 ]] && grep -qF "fedrl: $work/sh/runs/c000/seed-1/row.csv:2:" "$work/stderr" && grep -qF "row_digest: expected the digest of the row's other cells" "$work/stderr" &&
  "$fedrl" sweep "$sweep" --list --out "$work/sh" | grep -qxP '0\t0\t1\tbad\truns/c000/seed-1\tattack=adaming' && ok || { bad "an edited row.csv"; cat "$work/stderr"; }
cp "$work/row.keep" "$work/sh/runs/c000/seed-1/row.csv"
"$fedrl" sweep "$sweep" --shard 2/3 --out "$work/sh" --quiet >/dev/null 2>&1 || bad "--shard 2/3 failed"
"$fedrl" sweep "$sweep" --merge --out "$work/sh" >"$work/stdout" 2>"$work/stderr" && ok || { bad "--merge of a complete sweep: exit $?"; cat "$work/stderr"; }
cmp -s "$work/sh/results.csv" "$work/sw2/results.csv" && cmp -s "$work/sh/aggregate.csv" "$work/sw2/aggregate.csv" && ok || bad "merged tables differ from one machine's"
grep -q "^  attack=random  " "$work/stdout" && ok || bad "--merge printed no table"
[[ $("$fedrl" sweep "$sweep" --list --out "$work/sh" | cut -f4 | tr '\n' ' ') == "state done done done done " ]] && ok || bad "--list of a finished sweep"
# Once every run is there, the plain command runs nothing and writes the same tables.
rm "$work/sh/results.csv" "$work/sh/aggregate.csv"
"$fedrl" sweep "$sweep" --out "$work/sh" 2>"$work/stderr" >/dev/null
grep -q '0 to run, 4 reused' "$work/stderr" && cmp -s "$work/sh/results.csv" "$work/sw2/results.csv" && cmp -s "$work/sh/aggregate.csv" "$work/sw2/aggregate.csv" && ok || bad "the plain command after the shards"
# Two shards at once into one folder (as tasks on two machines sharing it); no temporary file left.
"$fedrl" sweep "$sweep" --shard 0/2 --jobs 1 --out "$work/sh2" --quiet >/dev/null 2>&1 &
p0=$!
"$fedrl" sweep "$sweep" --shard 1/2 --jobs 1 --out "$work/sh2" --quiet >/dev/null 2>&1
r1=$?
wait $p0
r0=$?
"$fedrl" sweep "$sweep" --merge --out "$work/sh2" --quiet >/dev/null 2>&1
[[ $r0 -eq 0 && $r1 -eq 0 ]] && cmp -s "$work/sh2/results.csv" "$work/sw2/results.csv" && cmp -s "$work/sh2/aggregate.csv" "$work/sw2/aggregate.csv" && ok || bad "two concurrent shards and --merge"
[[ -z $(find "$work/sh" "$work/sh2" "$work/sw2" -name '*.tmp*') ]] && ok || bad "temporary files left: $(find "$work/sh" "$work/sh2" "$work/sw2" -name '*.tmp*')"
# A trace edited between two shards: the first shard's run is of another configuration (the
# trace's contents are in config_hash), so --merge exits 3 naming it instead of mixing two traces,
# and the plain command runs it again.
mkdir -p "$work/tr"
printf 'client_id,offline_from_s,offline_to_s\nc0,0.5,0.6\nc1,0.2,0.3\nc2,0.1,0.15\nc3,0.3,0.4\n' >"$work/tr/avail.csv"
printf 'scenario = "%s/%s"\nseeds = [1, 2]\n[set]\n"run.episodes" = 5\n"run.eval_episodes" = 2\n"network.model" = "analytic"\n"network.availability_trace" = "%s"\n' \
  "$src" "$small" "$work/tr/avail.csv" >"$work/tr/sweep.toml"
"$fedrl" sweep "$work/tr/sweep.toml" --shard 0/2 --out "$work/tr/out" --quiet >/dev/null 2>&1 || bad "trace sweep: --shard 0/2 failed"
sed -i 's/^c0,0.5,0.6$/c0,0.5,0.7/' "$work/tr/avail.csv"
"$fedrl" sweep "$work/tr/sweep.toml" --shard 1/2 --out "$work/tr/out" --quiet >/dev/null 2>&1 || bad "trace sweep: --shard 1/2 failed"
"$fedrl" sweep "$work/tr/sweep.toml" --merge --out "$work/tr/out" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 3 && ! -e $work/tr/out/results.csv ]] && grep -qF "run 0 (c000 seed 1, all): its row.csv is of another configuration" "$work/stderr" && ok ||
  { bad "a trace edited between shards: --merge exit $rc"; cat "$work/stderr"; }
"$fedrl" sweep "$work/tr/sweep.toml" --out "$work/tr/out" >/dev/null 2>"$work/stderr"
grep -q "2 runs (1 configurations), 1 to run, 1 reused" "$work/stderr" && [[ -s $work/tr/out/results.csv ]] && ok ||
  { bad "a trace edited between shards: the rerun"; cat "$work/stderr"; }
# aggregate.csv counts, per metric, the seeds that gave a value: X_n is the number of results.csv
# cells of the configuration that are not empty, X_ci95 is empty below 2. The paper's n = 4 Random
# point: p_sa exists in 1 of 5 seeds (the other honest twins win nothing), and the table says so.
printf 'scenario = "%s/scenarios/paper/gridworld-adaming.toml"\nseeds = 5\n[grid]\n"federation.n_agents" = [4]\n"adversary.attack" = ["random"]\n' "$src" >"$work/n4.toml"
"$fedrl" sweep "$work/n4.toml" --jobs 2 --out "$work/n4" >"$work/stdout" 2>/dev/null || bad "n = 4 sweep failed"
/usr/bin/python3 - "$work/n4" <<'PY' && ok || bad "aggregate.csv X_n / X_ci95 do not match results.csv"
import csv, sys
d = sys.argv[1]
res = list(csv.DictReader(open(d + "/results.csv")))
agg = list(csv.DictReader(open(d + "/aggregate.csv")))
assert agg, "no rows"
for a in agg:
    rows = [r for r in res if r["config"] == a["config"]]
    assert int(a["seeds"]) == len(rows) == 5, a["seeds"]
    metrics = [k[:-5] for k in a if k.endswith("_mean")]
    assert "p_sa" in metrics and "win_ratio" in metrics
    for m in metrics:
        n = sum(1 for r in rows if r[m] not in ("", "null"))
        assert int(a[m + "_n"]) == n, (m, a[m + "_n"], n)
        assert (a[m + "_ci95"] == "") == (n < 2), (m, a[m + "_ci95"], n)
assert agg[0]["p_sa_n"] == "1", agg[0]["p_sa_n"]
assert agg[0]["win_ratio_n"] == "5"
PY
grep -qE '^  attack=random n_agents=4 +5 .*100\.00% +1$' "$work/stdout" && grep -q '^  n: the seeds with a p_sa' "$work/stdout" && ok ||
  { bad "sweep table lacks n for p_sa:"; cat "$work/stdout"; }
printf 'scenario = "%s/tests/data/golden/small.toml"\n[grid]\n"adversary.lamda" = [1, 2]\n' "$src" >"$work/badsweep.toml"
"$fedrl" sweep "$work/badsweep.toml" --out "$work/badsw" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 2 ]] && grep -q "badsweep.toml:3: adversary.lamda: expected a declared key (did you mean 'adversary.lambda'?)" "$work/stderr" && [[ ! -e $work/badsw ]] && ok || { bad "bad sweep key: exit $rc"; cat "$work/stderr"; }
printf 'scenario = "%s/tests/data/golden/small.toml"\n[grid]\n"federation.n_agents" = [0, 2]\n' "$src" >"$work/badsweep2.toml"
"$fedrl" sweep "$work/badsweep2.toml" --out "$work/badsw" >/dev/null 2>"$work/stderr"
[[ $? -eq 2 ]] && grep -q "badsweep2.toml:3: federation.n_agents: expected an integer in \[1, 100000\], found 0" "$work/stderr" && ok || { bad "bad sweep value"; cat "$work/stderr"; }
# Case axes: the cases of one axis are alternatives, two axes (2 x 3 cases) and a grid of 2 make
# 12 configurations, the first axis varying slowest, each with its cases' keys applied.
cat >"$work/axes.toml" <<TOML
scenario = "$src/tests/data/golden/small.toml"
[set]
"run.episodes" = 2
[grid]
"run.eval_episodes" = [1, 2]
[[case]]
axis = "x"
label = "a"
"federation.alpha_t" = 5.0
[[case]]
axis = "y"
label = "p"
"adversary.lambda" = 1.0
[[case]]
axis = "y"
label = "q"
"adversary.lambda" = 2.0
[[case]]
axis = "x"
label = "b"
"federation.alpha_t" = 20.0
[[case]]
axis = "y"
label = "r"
"adversary.lambda" = 3.0
TOML
"$fedrl" sweep "$work/axes.toml" --jobs 2 --out "$work/axes" --quiet >/dev/null 2>"$work/stderr" || { bad "case axes sweep failed"; cat "$work/stderr"; }
/usr/bin/python3 - "$work/axes" <<'PY' && ok || bad "case axes: wrong configurations"
import csv, json, sys
d = sys.argv[1]
agg = list(csv.DictReader(open(d + "/aggregate.csv")))
want = [f"{x} {y} eval_episodes={e}" for x in "ab" for y in "pqr" for e in (1, 2)]
assert [a["label"] for a in agg] == want, [a["label"] for a in agg]
for i, (x, y, e) in enumerate((x, y, e) for x in "ab" for y in "pqr" for e in (1, 2)):
    c = json.load(open(f"{d}/runs/c{i:03d}/seed-1/summary.json"))["config"]
    got = (c["federation"]["alpha_t"], c["adversary"]["lambda"], c["run"]["eval_episodes"])
    assert got == ({"a": 5.0, "b": 20.0}[x], [{"p": 1.0, "q": 2.0, "r": 3.0}[y]], e), (i, got)
PY
# A key set by the cases of two axes, or an axis that is not a string: exit 2 naming the line.
printf 'scenario = "%s/tests/data/golden/small.toml"\n[[case]]\naxis = "x"\n"adversary.lambda" = 1.0\n[[case]]\naxis = "y"\n"adversary.lambda" = 2.0\n' "$src" >"$work/badaxes.toml"
"$fedrl" sweep "$work/badaxes.toml" --out "$work/badax" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 2 ]] && grep -qF 'badaxes.toml:7: adversary.lambda: expected a key of one case axis only (axis "x" sets it), found axis "y" sets it too' "$work/stderr" && [[ ! -e $work/badax ]] && ok || { bad "key in two case axes: exit $rc"; cat "$work/stderr"; }
printf 'scenario = "%s/tests/data/golden/small.toml"\n[[case]]\naxis = 3\n"adversary.lambda" = 1.0\n' "$src" >"$work/badaxes2.toml"
"$fedrl" sweep "$work/badaxes2.toml" --out "$work/badax" >/dev/null 2>"$work/stderr"
rc=$?
[[ $rc -eq 2 ]] && grep -qF 'badaxes2.toml:3: case.axis: expected a non-empty string naming the case'"'"'s axis, found 3' "$work/stderr" && ok || { bad "case axis not a string: exit $rc"; cat "$work/stderr"; }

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

# No input makes fedrl print NaN: parameters that outgrow the doubles (an absurd learning rate, or
# an attack at lambda = n - 1) are reported as an overflow, and the run is still a run.
"$fedrl" run "$small" --set learner.lr=1e300 --set run.episodes=3 --out "$work/overflow" >"$work/stdout" 2>&1
rc=$?
[[ $rc -eq 0 ]] && grep -q '^  consensus std        overflow (the parameters outgrew the doubles)$' "$work/stdout" &&
  ! grep -qiw 'nan' "$work/stdout" && grep -q '"consensus_std": null' "$work/overflow/summary.json" &&
  grep -q '^  overflow             consensus statistics not finite from round 1 (' "$work/stdout" &&
  grep -q '"consensus_from_round": 1,' "$work/overflow/summary.json" && ok ||
  { bad "overflowing parameters: exit $rc"; cat "$work/stdout"; }
"$fedrl" run "$small" --set federation.alpha_min=1 --set federation.alpha_t=1e-310 --set run.episodes=3 \
  --out "$work/alpha" >"$work/stdout" 2>&1
grep -qE '^  consensus std        [0-9]+\.[0-9]{4}$' "$work/stdout" && ok || { bad "alpha_min = 1, alpha_t = 1e-310"; cat "$work/stdout"; }
# fedrl run reports progress per episode, not per 100 ms of simulated time: an outage of 1e9 s
# (1e10 slices of 100 ms before) is one jump of the clock. The limit only catches a hang.
timeout 60 "$fedrl" run "$small" --set network.model=analytic --set 'network.outages="agent:1@0-1e9"' \
  --set run.episodes=3 --out "$work/idle" >"$work/stdout" 2>&1
rc=$?
[[ $rc -eq 0 ]] && grep -qE '^  simulated time       1000000000\.[0-9]+ s$' "$work/stdout" && ok ||
  { bad "a run with a 1e9 s outage: exit $rc"; cat "$work/stdout"; }

# docs/reference.md is exactly what fedrl explain --markdown prints.
if diff -u "$src/docs/reference.md" <("$fedrl" explain --markdown) >"$work/reference.diff"; then
  ok
else
  bad "docs/reference.md is out of date (regenerate: fedrl explain --markdown > docs/reference.md)"
  head -20 "$work/reference.diff"
fi

# explain prints the reference and every registered component.
"$fedrl" explain | grep -q "federation.n_agents (int, agents) = 12" && ok || bad "explain"
for name in fedrl coma mean median trimmed_mean krum multi_krum geometric_median centered_clipping norm_clipping ipm alie min_max min_sum sign_flip noise random_action reward_flip; do
  "$fedrl" explain | grep -q "^  $name: " || { bad "explain lacks $name"; continue; }
  ok
done
# A robust aggregator runs and reports its fallbacks; an omniscient attack runs.
"$fedrl" run "$small" --set defense.aggregator=krum --set defense.f=0 --set adversary.attack=alie --set adversary.knowledge=omniscient --out "$work/krum" --quiet >/dev/null 2>&1 && grep -q '"fallback_replies": 0' "$work/krum/summary.json" && ok || bad "krum + alie run"

# A run's episodes run on --jobs threads (default: the cores): the outputs do not depend on it.
par=(run "$small" --set federation.n_agents=200 --set run.episodes=20 --set run.eval_episodes=2 --quiet)
"$fedrl" "${par[@]}" --jobs 1 --out "$work/jobs1" >/dev/null 2>&1 &&
  "$fedrl" "${par[@]}" --jobs 3 --out "$work/jobs3" >/dev/null 2>&1 &&
  [[ -n $(fingerprint "$work/jobs1") && $(fingerprint "$work/jobs1") == $(fingerprint "$work/jobs3") ]] &&
  cmp -s "$work/jobs1/episodes.csv" "$work/jobs3/episodes.csv" &&
  cmp -s "$work/jobs1/consensus.csv" "$work/jobs3/consensus.csv" && ok ||
  bad "--jobs 1 and --jobs 3 differ: $(fingerprint "$work/jobs1") $(fingerprint "$work/jobs3")"

# Runs of 10,000 agents or more (not on simgrid) run in fedrl-mimalloc where it is built next to
# fedrl (summary.json says which allocator served the run), with the same results as under
# glibc's malloc (FEDRL_ALLOCATOR=glibc keeps them in fedrl); smaller runs stay in fedrl. Without
# fedrl-mimalloc (the sanitizer build) a large run goes on in fedrl and says so.
big=(run "$small" --set federation.n_agents=10000 --set run.episodes=1 --set run.eval_episodes=0)
allocator() { sed -n 's/.*"allocator": "\([a-z]*\)".*/\1/p' "$1/summary.json"; }
"$fedrl" "${big[@]}" --out "$work/big" >/dev/null 2>"$work/big.err"
FEDRL_ALLOCATOR=glibc "$fedrl" "${big[@]}" --quiet --out "$work/big-glibc" >/dev/null 2>&1
if [[ -x "$(dirname "$fedrl")/fedrl-mimalloc" ]]; then
  [[ $(allocator "$work/big") == mimalloc && $(allocator "$work/big-glibc") == glibc &&
     $(allocator "$work/good") == glibc && -n $(fingerprint "$work/big") &&
     $(fingerprint "$work/big") == $(fingerprint "$work/big-glibc") ]] && ok ||
    bad "a 10,000-agent run in fedrl-mimalloc: allocators $(allocator "$work/big")/$(allocator "$work/big-glibc")/$(allocator "$work/good"), fingerprints $(fingerprint "$work/big") $(fingerprint "$work/big-glibc")"
else
  [[ $(allocator "$work/big") == glibc ]] && grep -q "fedrl-mimalloc is not installed" "$work/big.err" &&
    [[ $(fingerprint "$work/big") == $(fingerprint "$work/big-glibc") ]] && ok ||
    bad "a 10,000-agent run without fedrl-mimalloc"
fi

# fedrl bench-case (started by fedrl bench) refuses what it was not meant to get.
for a in "ideal x 3" "wifi 100 2" "ideal 1 2" "ideal 1000 0" "ideal 1000"; do
  "$fedrl" bench-case $a >/dev/null 2>"$work/stderr"
  rc=$?
  [[ $rc -eq 2 ]] && grep -q "usage: fedrl bench-case" "$work/stderr" && ok || bad "bench-case $a: exit $rc"
done

echo "e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
