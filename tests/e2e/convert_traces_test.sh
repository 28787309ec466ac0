#!/usr/bin/env bash
# tools/convert_fedscale_traces.py on small pickles with FedScale's structure (made here), against
# the CSV files worked out by hand, and fedrl run on the result. Usage: convert_traces_test.sh
# FEDRL_BINARY SOURCE_DIR
set -euo pipefail
fedrl=$1
src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
/usr/bin/python3 - <<'PY'
import pickle
# client_device_capacity: ms per sample, kbit/s
capacity = {1: {"computation": 50.0, "communication": 8000.0},
            7: {"computation": 2.0, "communication": 1000.0}}
# client_behave_trace: online in [active[j], inactive[j]] of a cycle of finish_time s
behave = {1: {"duration": 100, "active": [10, 50], "inactive": [30, 80], "finish_time": 100,
              "model": "m"},
          7: {"duration": 100, "active": [0], "inactive": [100], "finish_time": 100, "model": "m"},
          9: {"duration": 100, "active": [5], "inactive": [6], "finish_time": 10, "model": "m"}}
pickle.dump(capacity, open("capacity", "wb"))
pickle.dump(behave, open("behave", "wb"))
PY
/usr/bin/python3 "$src/tools/convert_fedscale_traces.py" capacity behave out --horizon 250 2>stderr
# step = 50 ms / 1000, update = 2 x 0.05 x 100 samples, bandwidth = 8000 kbit/s x 125
cat >want-devices <<'CSV'
client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s
1,0.05,10,1000000,1000000,0
7,0.002,0.4,125000,125000,0
CSV
# client 1 offline in [0, 10), [30, 50), [80, 100) of every 100 s, to 250 s ([80, 100) and
# [100, 110) merged); client 7 always online; client 9 has no capacity entry
cat >want-availability <<'CSV'
client_id,offline_from_s,offline_to_s
1,0,10
1,30,50
1,80,110
1,130,150
1,180,210
1,230,250
CSV
diff want-devices out/devices.csv
diff want-availability out/availability.csv
grep -q "^1 behave-trace clients without a capacity entry left out$" stderr
cat >s.toml <<'TOML'
[run]
episodes = 2
eval_episodes = 1
[federation]
n_agents = 2
[timing]
device_trace = "out/devices.csv"
[network]
model = "analytic"
availability_trace = "out/availability.csv"
TOML
"$fedrl" run s.toml --out run --quiet >/dev/null
# agent 0 (client 1) is offline at 0: its first episode ends after 10 s
first=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i } NR > 1 && $c["agent"] == 0 && $c["episode"] == 1 { print $c["sim_time"] }' run/episodes.csv)
awk -v t="$first" 'BEGIN { exit !(t > 10) }'

# Bad input: exit 2, one message naming the file, the client and the field, and nothing written.
/usr/bin/python3 - <<'PY'
import pickle
pickle.dump({"a,b": {"computation": 1, "communication": 1}}, open("comma", "wb"))
pickle.dump({1: {"computation": float("nan"), "communication": 1}}, open("nan", "wb"))
pickle.dump({1: {"computation": -1, "communication": 1}}, open("negative", "wb"))
pickle.dump({1: {"computation": 1, "communication": float("inf")}}, open("inf", "wb"))
pickle.dump({1: {"active": [10, 5], "inactive": [30, 8], "finish_time": 100}}, open("order", "wb"))
pickle.dump({1: {"active": [0], "inactive": [1e-9], "finish_time": 1e-6}}, open("tiny", "wb"))
pickle.dump([1, 2], open("list", "wb"))
open("junk", "w").write("not a pickle")
PY
refused() {  # refused WANT ARGS...: exit 2, one line on stderr containing WANT, no output folder
  local want=$1
  shift
  rm -rf bad-out
  local rc=0
  /usr/bin/python3 "$src/tools/convert_fedscale_traces.py" "$@" 2>err || rc=$?
  if [[ $rc -ne 2 || $(wc -l <err) -ne 1 || -e bad-out ]] || ! grep -qF -- "$want" err; then
    echo "FAIL: convert_fedscale_traces.py $*: exit $rc, expected 2 and one message with '$want'"
    cat err
    exit 1
  fi
}
refused "comma: client 'a,b': expected a client id of letters" comma behave bad-out
refused "nan: client '1': computation: expected a number >= 0" nan behave bad-out
refused "negative: client '1': computation: expected a number >= 0" negative behave bad-out
refused "inf: client '1': communication: expected a number > 0" inf behave bad-out
refused "order: client '1': expected online spans in order" capacity order bad-out
refused "tiny: client '1': finish_time: expected at most 10000000 windows" capacity tiny bad-out
refused "list: expected a client_behave_trace file (a dict of clients), found list" capacity list bad-out
refused "junk: expected a client_device_capacity file (a pickle)" junk behave bad-out
refused "--horizon: expected a number > 0" capacity behave bad-out --horizon inf
refused "--latency: expected a number >= 0" capacity behave bad-out --latency nan
echo "convert_fedscale_traces: ok"
