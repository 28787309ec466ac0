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
echo "convert_fedscale_traces: ok"
