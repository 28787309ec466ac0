#!/usr/bin/python3
"""Converts FedScale's device traces (pickles) into fedrl's trace files (CSV).

    tools/convert_fedscale_traces.py CAPACITY_PICKLE BEHAVE_PICKLE OUT_DIR
        [--horizon 604800] [--latency 0] [--step-samples 1] [--update-samples 100]

Writes OUT_DIR/devices.csv (timing.device_trace) and OUT_DIR/availability.csv
(network.availability_trace); formats in fedrl's docs/networks.md, "Device and availability traces".

FedScale's files (its client manager reads them with pickle.load):
- client_device_capacity: {client_id: {'computation': ms per sample (a model's inference
  latency), 'communication': bandwidth in kbit/s}}.
- client_behave_trace: {client_id: {'active': [s], 'inactive': [s], 'finish_time': s,
  'duration': ..., 'model': ...}}: client is online in [active[j], inactive[j]] of a cycle that
  repeats every finish_time seconds (FedScale takes the time modulo finish_time).

Mapping and units (what is assumed is said so):
- client_id -> client_id (as text). Clients are written in increasing id order.
- step_time_s = computation / 1000 x --step-samples: ASSUMED one environment step costs the
  forward pass of --step-samples samples (default 1).
- update_time_s = 2 x computation / 1000 x --update-samples: FedScale counts a backward pass as
  twice the forward one (its augmentation factor 3 = 1 forward + 2 backward); the local update is
  ASSUMED to be the backward pass over --update-samples samples (default 100, env.max_steps'
  default: the samples of one episode).
- upload_bytes_per_s = download_bytes_per_s = communication x 1000 / 8 (kbit/s -> bytes/s;
  FedScale has one bandwidth for both directions).
- latency_s = --latency (FedScale has none; default 0).
- offline windows: per cycle, [0, active[0]) if active[0] > 0, [inactive[j], active[j + 1]), and
  [inactive[-1], finish_time) if inactive[-1] < finish_time; the cycle is unrolled every
  finish_time seconds up to --horizon (default 7 days), windows clipped to it, and the file is
  used with network.availability_period = 0 (fedrl has one period for all clients, FedScale one
  per client). Touching windows are merged. A behave-trace client without a capacity entry is
  left out (fedrl refuses availability rows of clients the device trace lacks), and counted on
  stderr.
Standard library only.
"""
import argparse
import os
import pickle
import sys


def offline_windows(trace, horizon):
    active, inactive = list(trace["active"]), list(trace["inactive"])
    period = float(trace["finish_time"])
    if len(active) != len(inactive) or period <= 0:
        raise ValueError("active and inactive of different lengths, or finish_time <= 0")
    cycle = []
    if active and active[0] > 0:
        cycle.append((0.0, float(active[0])))
    for j in range(len(active) - 1):
        if active[j + 1] > inactive[j]:
            cycle.append((float(inactive[j]), float(active[j + 1])))
    if inactive and inactive[-1] < period:
        cycle.append((float(inactive[-1]), period))
    if not active:
        cycle = [(0.0, period)]
    out = []
    base = 0.0
    while base < horizon and cycle:
        for a, b in cycle:
            a, b = base + a, min(base + b, horizon)
            if a >= horizon or b <= a:
                continue
            if out and out[-1][1] >= a:
                out[-1] = (out[-1][0], max(out[-1][1], b))
            else:
                out.append((a, b))
        base += period
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("capacity")
    ap.add_argument("behave")
    ap.add_argument("out_dir")
    ap.add_argument("--horizon", type=float, default=7 * 86400.0)
    ap.add_argument("--latency", type=float, default=0.0)
    ap.add_argument("--step-samples", type=float, default=1.0)
    ap.add_argument("--update-samples", type=float, default=100.0)
    a = ap.parse_args()
    with open(a.capacity, "rb") as f:
        capacity = pickle.load(f)
    with open(a.behave, "rb") as f:
        behave = pickle.load(f)
    os.makedirs(a.out_dir, exist_ok=True)
    dev = ["client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s"]
    for cid in sorted(capacity):
        c = capacity[cid]
        per_sample = float(c["computation"]) / 1000.0
        bw = float(c["communication"]) * 1000.0 / 8.0
        dev.append("%s,%.9g,%.9g,%.9g,%.9g,%.9g" % (cid, per_sample * a.step_samples,
                                                    2.0 * per_sample * a.update_samples, bw, bw,
                                                    a.latency))
    avail = ["client_id,offline_from_s,offline_to_s"]
    skipped = 0
    for cid in sorted(behave):
        if cid not in capacity:
            skipped += 1
            continue
        for f, t in offline_windows(behave[cid], a.horizon):
            avail.append("%s,%.9g,%.9g" % (cid, f, t))
    for name, lines in (("devices.csv", dev), ("availability.csv", avail)):
        with open(os.path.join(a.out_dir, name), "w") as f:
            f.write("\n".join(lines) + "\n")
    if skipped:
        print("%d behave-trace clients without a capacity entry left out" % skipped,
              file=sys.stderr)


if __name__ == "__main__":
    main()
