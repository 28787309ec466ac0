#!/usr/bin/env bash
# The corpus of bad inputs (ctest bad-inputs): every case must exit 2 within the time limit (no
# abort, no hang), print one message on stderr that names where the culprit is (FILE:LINE, --set,
# --seed or --out) and its key and contains the expected text, and leave no output directory.
# The scenario and sweep files of the cases are in tests/data/bad/ (each says in its first line what
# is wrong with it). Usage: bad_inputs.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$1
src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
pass=0
fail=0
cd "$src/tests/data" || exit 1

# bad NAME EXPECTED ARGS...: one case. EXPECTED is a fixed string the message must contain.
bad() {
  local name=$1 want=$2
  shift 2
  local out="$work/out-$name" a extra=()
  for a in "$@"; do [[ $a == --out ]] && out=""; done  # the case tests --out itself
  [[ -n $out ]] && extra=(--out "$out")
  timeout 60 "$fedrl" "$@" "${extra[@]}" >"$work/stdout" 2>"$work/all" </dev/null
  local rc=$?
  grep -v '^fedrl: *[0-9.]*% done, ' "$work/all" >"$work/stderr"  # progress of a slow run
  local why="" lines
  lines=$(wc -l <"$work/stderr")
  if [[ $rc -ne 2 ]]; then
    why="exit $rc, expected 2"
  elif [[ $lines -ne 1 && ! ($lines -eq 2 && $(sed -n 2p "$work/stderr") == "Try 'fedrl "*) ]]; then
    why="expected one message on stderr (and a command-line mistake's hint)"
  elif ! grep -qE '^fedrl: ([^ :]+(:[0-9]+)?|--set|--seed|--out): ' "$work/stderr"; then
    why="the message does not start with a location"
  elif ! grep -qF -- "$want" "$work/stderr"; then
    why="the message lacks '$want'"
  elif [[ -n $out && -e $out ]]; then
    why="wrote $out"
  fi
  if [[ -n $why ]]; then
    fail=$((fail + 1))
    echo "FAIL: $name: $why"
    cat "$work/stderr"
  else
    pass=$((pass + 1))
  fi
}

F=../../scenarios/paper/gridworld-fedrl.toml
C=../../scenarios/paper/gridworld-coma-adaming.toml
S=golden/small.toml
short=(--set run.episodes=3 --set run.eval_episodes=2)

# Integers cut to 32 bits after a 64-bit check.
bad episodes-file "bad/episodes.toml:3: run.episodes: expected an integer in [1, 2147483647], found 4294967297" run bad/episodes.toml
bad episodes-2^31 "--set: run.episodes: expected an integer in [1, 2147483647], found 2147483648" run $F --set run.episodes=2147483648
bad eval-episodes "--set: run.eval_episodes: expected an integer in [0, 2147483647], found 4294967297" run $F --set run.eval_episodes=4294967297
bad max-steps "--set: env.max_steps: expected an integer in [0, 2147483647], found 4294967297" run $F --set env.max_steps=4294967297
bad start-episode "--set: adversary.start_episode: expected an integer or an array of integers in [1, 2147483647], found 4294967297" run $F --set adversary.agents=0 --set adversary.start_episode=4294967297
bad base-comm-file "bad/base-comm.toml:5: coma.base_comm: expected an integer in [1, 2147483647], found 4294967296" run bad/base-comm.toml
bad base-comm "--set: coma.base_comm: expected an integer in [1, 2147483647], found 4294967296" run $C --set coma.base_comm=4294967296
bad low-comm "--set: coma.low_comm: expected an integer in [1, 2147483647], found 4294967296" run $C --set coma.low_comm=4294967296
bad high-comm "--set: coma.high_comm: expected an integer in [1, 2147483647], found 4294967296" run $C --set coma.high_comm=4294967296
bad target-window "bad/target-window.toml:3: run.target_window: expected an integer in [1, 2147483647], found 2147483648" run bad/target-window.toml
bad header-bytes "--set: network.header_bytes: expected an integer in [0, 2147483647], found 2147483648" run $F --set network.header_bytes=2147483648

# Times beyond the nanosecond clock, one key at a time and added up.
bad step-time-file "bad/step-time.toml:3: timing.step_time: expected a number or an array of numbers in [0, 9223372036], found 10000000000.0" run bad/step-time.toml
bad step-time "--set: timing.step_time: expected a number or an array of numbers in [0, 9223372036], found 10000000000.0" run $F --set timing.step_time=1e10
bad update-time "--set: timing.update_time: expected a number or an array of numbers in [0, 9223372036], found 1e+300" run $F --set timing.update_time=1e300
bad aggregation-time "bad/aggregation-time.toml:3: federation.aggregation_time: expected a finite number in [0, 9223372036], found 1e+300" run bad/aggregation-time.toml
bad aggregation-time-set "--set: federation.aggregation_time: expected a finite number in [0, 9223372036], found 1e+300" run $F --set federation.aggregation_time=1e300
bad reply-timeout "bad/reply-timeout.toml:3: federation.reply_timeout: expected a finite number in [0, 9223372036], found 1e+300" run bad/reply-timeout.toml
bad retransmit-timeout "bad/retransmit-timeout.toml:4: network.retransmit_timeout: expected a finite number in [5e-10, 9223372036], found 1e-10" run bad/retransmit-timeout.toml
bad deadline-rounds-to-0 "--set: federation.deadline: expected a finite number in [5e-10, 9223372036], found 1e-310" run $F --set federation.deadline=1e-310
bad latency-exp "bad/latency-exp.toml:4: network.latency: expected a number >= 0" run bad/latency-exp.toml
bad latency-exp-set '--set: network.latency: expected a number >= 0, uniform(a,b) with 0 <= a <= b, normal(m,sd>=0), lognormal(mu,sigma>=0) or exp(mean>0), whose every draw fits the clock (<= 9223372036 s), found "exp(1e300)" (it can draw 3.67e+301 s)' run $F --set network.model=analytic --set 'network.latency="exp(1e300)"'
bad latency-normal "whose every draw fits the clock (<= 9223372036 s), found \"normal(1e9,1e9)\" (it can draw 9.57e+09 s)" run $F --set network.model=analytic --set 'network.latency="normal(1e9,1e9)"'
bad bandwidth-tiny "bad/bandwidth-tiny.toml:4: network.bandwidth: expected links on which the largest message (1360 bytes) crosses within the clock's range" run bad/bandwidth-tiny.toml
bad bandwidth-tiny-set "--set: network.bandwidth: expected links on which the largest message" run $F --set network.model=analytic --set 'network.bandwidth="1e-300"'
bad bandwidth-lognormal 'bad/bandwidth-lognormal.toml:4: network.bandwidth: expected a positive number, uniform(a,b) with 0 < a <= b, normal(m,sd) or lognormal(mu,sigma) whose every draw is finite and > 0, found "lognormal(-1000,0)" (it can draw 0)' run bad/bandwidth-lognormal.toml
bad bandwidth-exp 'bad/bandwidth-exp.toml:4: network.bandwidth: expected a positive number' run bad/bandwidth-exp.toml
bad bandwidth-inf 'found "lognormal(1000,0)" (it can draw inf)' run $F --set network.model=analytic --set 'network.bandwidth="lognormal(1000,0)"'
bad server-bandwidth "--set: network.server_bandwidth: expected links on which the largest message" run $F --set network.model=simgrid --set network.server_bandwidth=1e-300
bad outage-clock 'bad/outage-clock.toml:4: network.outages: expected windows "agent:I@A-B", "uplink:I@A-B", "downlink:I@A-B" or "server@A-B" with 0 <= A < B <= 9223372036 seconds' run bad/outage-clock.toml
bad episode-time "bad/episode-time.toml:3: timing.step_time: expected an episode (env.max_steps x timing.step_time + timing.update_time) within the clock's range (9223372036 s), found 100 x 1000000000 s + 0.002 s for agent 0" run bad/episode-time.toml
bad cross-eval-time "--set: coma.eval_episodes: expected a cross-evaluation (coma.eval_episodes x env.max_steps x timing.step_time) within the clock's range" run $C --set timing.step_time=1e6 --set coma.eval_episodes=100000
bad run-time "bad/run-time.toml:5: timing.step_time: expected durations whose run fits the clock's range (9223372036 s, about 292 years), found timing.step_time = [1000000.0]: the run passes it after" run bad/run-time.toml
bad run-time-episodes "also set: run.episodes = 100000, env.max_steps = 100" run $F --set timing.step_time=1e7 --set run.episodes=100000

# Values that were silently ignored or changed meaning.
bad loss-ideal 'bad/loss-ideal.toml:3: network.loss: expected 0 with network.model = "ideal"' run bad/loss-ideal.toml
bad outages-ideal 'bad/outages-ideal.toml:3: network.outages: expected no windows with network.model = "ideal"' run bad/outages-ideal.toml
bad jitter-simgrid 'bad/jitter-simgrid.toml:4: network.jitter: expected 0 with network.model = "simgrid" (only "analytic" models jitter)' run bad/jitter-simgrid.toml
bad set-newline "--set: run.episodes: expected one value (TOML syntax, or a bare word), found \"3\\nrun.eval_episodes=2\" (more than one value)" run $F --set $'run.episodes=3\nrun.eval_episodes=2'
bad set-bare-newline "--set: run.name: expected one value (TOML syntax, or a bare word on one line), found \"a\\nb\" (a line break in the value)" run $F --set $'run.name=a\nb'
bad sweep-seed-grid "bad/sweep-seed-grid.toml:4: run.seed: expected the seeds in the sweep's \`seeds\` key (a count or a list), found run.seed in [grid]" sweep bad/sweep-seed-grid.toml
bad sweep-seed-set "bad/sweep-seed-set.toml:4: run.seed: expected the seeds in the sweep's \`seeds\` key" sweep bad/sweep-seed-set.toml
bad sweep-seed-case "bad/sweep-seed-case.toml:5: run.seed: expected the seeds in the sweep's \`seeds\` key (a count or a list), found run.seed in [[case]]" sweep bad/sweep-seed-case.toml
bad sweep-seeds-twice "bad/sweep-seeds-twice.toml:3: seeds: expected distinct seeds (each is one run), found 3 twice" sweep bad/sweep-seeds-twice.toml
bad sweep-table "bad/sweep-table.toml:4: run.name: expected a string, found a table" sweep bad/sweep-table.toml
bad sweep-date "bad/sweep-date.toml:4: run.name: expected a string, found a date or time" sweep bad/sweep-date.toml

# Not a regular file: refused without blocking.
mkfifo "$work/fifo.toml"
bad fifo "fifo.toml: expected a scenario file (a readable regular file), found a FIFO" run "$work/fifo.toml"
bad sweep-fifo "fifo.toml: expected a sweep file (a readable regular file), found a FIFO" sweep "$work/fifo.toml"
bad dev-null "/dev/null: expected a scenario file (a readable regular file), found a character device" run /dev/null
bad directory "bad: expected a scenario file (a readable regular file), found a directory" run bad
bad sweep-dot "bad/sweep-dot.toml:2: scenario: bad/.: expected a scenario file (a readable regular file), found a directory" sweep bad/sweep-dot.toml
printf '[env]\nmazes = ["%s"]\n' "$work/fifo.toml" >"$work/maze-fifo.toml"
printf '[network]\nmodel = "analytic"\navailability_trace = "%s"\n' "$work/fifo.toml" >"$work/trace-fifo.toml"
bad trace-fifo "trace-fifo.toml:3: network.availability_trace: $work/fifo.toml: expected a trace file (a readable regular file), found a FIFO" run "$work/trace-fifo.toml"
bad maze-fifo "maze-fifo.toml:2: env.mazes: $work/fifo.toml: expected a maze file (a readable regular file), found a FIFO" run "$work/maze-fifo.toml"

# Output: an unwritable --out is found before the run.
touch "$work/a-file"
bad out-file "--out: expected a directory fedrl can write, found \"$work/a-file\" (a file)" run $S "${short[@]}" --out "$work/a-file"
bad out-under-file "--out: expected a directory fedrl can write, found \"$work/a-file/x\" (\"$work/a-file\" is a file)" run $S "${short[@]}" --out "$work/a-file/x"
bad out-proc "--out: expected a directory fedrl can write, found \"/proc/fedrl-x\" (cannot be created" run $S "${short[@]}" --out /proc/fedrl-x
bad sweep-out-file "--out: expected a directory fedrl can write, found \"$work/a-file\" (a file)" sweep golden/sweep-small.toml --out "$work/a-file"

# Messages blame the file, the line and the key that hold the culprit.
bad lossy-file 'bad/lossy-no-timeout.toml:6: network.transport: expected "reliable" unless federation.reply_timeout > 0' run bad/lossy-no-timeout.toml
bad lossy-set '--set: network.transport: expected "reliable" unless federation.reply_timeout > 0' run $F --set network.model=analytic --set federation.rounds=async --set network.transport=lossy
bad sweep-cross 'bad/sweep-cross.toml:5: network.transport: expected "reliable" with federation.rounds = "sync", found "lossy"' sweep bad/sweep-cross.toml
bad seed-option '--seed: expected an integer >= 0, found "-3"' run $S --seed=-3

# Trace files (tests/data/bad/traces/, each checked in tests/trace_test.cpp): FILE:LINE:COLUMN inside.
bad trace-overlap 'bad/trace-overlap.toml:4: network.availability_trace: bad/traces/overlapping-windows.csv:5:3: offline_from_s: expected windows of one client that do not overlap' run bad/trace-overlap.toml
bad trace-negative 'timing.device_trace: golden/../bad/traces/negative-time.csv:4:3: step_time_s: expected a duration in [0, 9223372036] s, found -0.5' run $S --set timing.device_trace='"../bad/traces/negative-time.csv"' --set network.model=analytic

# A trace's bad values are blamed on the trace's file, line and column, not on the keys it replaces.
T=../../tests/data/bad/traces
bad trace-slow-link "bad/traces/slow-link.csv:4:15: upload_bytes_per_s: expected links on which the largest message (1360 bytes) crosses within the clock's range" run $F --set federation.n_agents=2 --set network.model=analytic --set timing.device_trace="\"$T/slow-link.csv\""
bad trace-slow-device "bad/traces/slow-device.csv:4:3: step_time_s: expected an episode (env.max_steps x step_time_s + update_time_s) within the clock's range" run $F --set federation.n_agents=2 --set timing.device_trace="\"$T/slow-device.csv\""
bad trace-slow-run "bad/traces/slow-run.csv:4:3: step_time_s: expected episodes whose run fits the clock's range" run $F --set federation.n_agents=2 --set timing.device_trace="\"$T/slow-run.csv\""
bad trace-period-alone "--set: network.availability_period: expected 0 without network.availability_trace, found 5" run $F --set federation.n_agents=2 --set timing.device_trace="\"$T/devices.csv\"" --set network.availability_period=5
# No hang: a message that can never cross in any online stretch of a periodic trace is refused.
bad trace-short-online 'bad/short-online.toml:8: network.availability_trace: bad/traces/short-online.csv:4:1: client_id: expected a client online long enough for the largest message (1360 bytes) to cross its links, found "a" online for at most 0.01 s at a time' run bad/short-online.toml
# A run that passes the clock's range because its trace keeps an agent offline blames the trace.
bad trace-clock "bad/trace-clock.toml:6: network.availability_trace: expected durations whose run fits the clock's range (9223372036 s, about 292 years), found network.availability_trace = \"traces/rare-online.csv\": the run passes it after" run bad/trace-clock.toml
# Messages: sub-nanosecond windows, control bytes shown escaped, an empty file's line 1.
bad trace-subnanosecond "bad/traces/subnanosecond.csv:3:5: offline_to_s: expected a window of at least 1 ns (times are rounded to whole nanoseconds), found [0, 1e-310) s, which rounds to [0, 0) ns" run $F --set network.model=analytic --set network.availability_trace="\"$T/subnanosecond.csv\""
bad trace-control-chars 'bad/traces/control-chars.csv:3:3: offline_from_s: expected a finite decimal number, found "1\x0d\x002"' run $F --set network.model=analytic --set network.availability_trace="\"$T/control-chars.csv\""
bad trace-empty "bad/traces/empty.csv:1:1: expected a header line naming the columns client_id, offline_from_s, offline_to_s, found an empty file" run $F --set network.model=analytic --set network.availability_trace="\"$T/empty.csv\""
head -c 60000000 /dev/zero | tr '\0' 7 | sed '1s/^/client_id,offline_from_s,offline_to_s\na,/' >"$work/long-field.csv"
bad trace-long-field "long-field.csv:2:1: expected lines of at most 1048576 bytes, found a longer one" run $F --set network.model=analytic --set network.availability_trace="\"$work/long-field.csv\""

# Memory: a run or sweep whose estimate exceeds the machine's memory or run.memory_limit is
# refused before it starts, with the estimate.
bad memory-machine "--set: run.episodes: expected a run whose memory estimate fits in the machine's memory" run $F --set federation.n_agents=100000 --set run.episodes=100000
bad memory-limit "--set: run.memory_limit: expected a run whose memory estimate fits in run.memory_limit = 1e+06 bytes (976.6 kiB), found an estimate of" run $S --set run.memory_limit=1e6
bad memory-events "--set: run.events: expected a run whose memory estimate fits in the machine's memory" run $F --set run.events=true --set run.episodes=100000000
bad memory-seeds "bad/sweep-seeds-huge.toml:3: seeds: expected a sweep whose memory estimate fits in" sweep bad/sweep-seeds-huge.toml
# Sweep sizes in 64 bits: 2^32 runs, 65536 x 65537, 2^31, and 2^31 - 65536 (which must fit memory).
# (A [grid]'s keys are taken in sorted order: run.eval_episodes, then run.target_window.)
grid_sweep() {  # grid_sweep FILE A B: a sweep over A values of run.target_window x B of run.eval_episodes
  { echo "scenario = \"$src/tests/data/golden/small.toml\""
    echo "[grid]"
    echo "\"run.target_window\" = [$(seq -s, 1 "$2")]"
    echo "\"run.eval_episodes\" = [$(seq -s, 0 $(($3 - 1)))]"; } >"$1"
}
grid_sweep "$work/grid-2p32.toml" 65536 65536
bad sweep-2p32 "grid-2p32.toml:3: grid.run.target_window: expected a sweep of at most 2147483647 runs (configurations x seeds), found 4294967296 runs (65536 configurations x 65536 values of run.target_window x 1 seeds)" sweep "$work/grid-2p32.toml"
grid_sweep "$work/grid-odd.toml" 65536 65537
bad sweep-65537 "found 4295032832 runs" sweep "$work/grid-odd.toml"
grid_sweep "$work/grid-2p31.toml" 65536 32768
bad sweep-2p31 "found 2147483648 runs" sweep "$work/grid-2p31.toml" --list
grid_sweep "$work/grid-big.toml" 65536 32767
bad sweep-big-memory "grid-big.toml:3: grid.run.target_window: expected a sweep whose memory estimate fits in" sweep "$work/grid-big.toml"

echo "bad inputs: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
