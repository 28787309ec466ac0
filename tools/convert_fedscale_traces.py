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
- Refused (exit 2, one message naming the file, the client and the field, nothing written): a
  file that is not such a pickle, a client id fedrl cannot take (fedrl's ids: letters, digits
  and _ - . :), a computation or communication that is not a finite number >= 0 (> 0 for
  communication), active/inactive times out of order or outside [0, finish_time], a finish_time
  <= 0, options that are not finite (--horizon > 0 and within fedrl's clock), and more than
  10,000,000 windows in all (a tiny finish_time over a long horizon).
Standard library only.
"""
import argparse
import math
import os
import pickle
import re
import sys

CLOCK_MAX_S = 9223372036.0  # fedrl's clock: int64 nanoseconds
MAX_WINDOWS = 10_000_000  # windows written in all, at most (a bound on memory and file size)
ID = re.compile(r"^[A-Za-z0-9_.:-]+$")  # fedrl's client ids


class Bad(Exception):
    """Bad input: one message naming the file, the client and field, expected and found."""


def number(where, v, lo, hi=CLOCK_MAX_S, lo_open=False):
    """v as a float in [lo, hi] (lo excluded if lo_open), else Bad naming `where`."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        x = None
    ok = x is not None and math.isfinite(x) and (x > lo if lo_open else x >= lo) and x <= hi
    if not ok:
        raise Bad(f"{where}: expected a number {'>' if lo_open else '>='} {lo:g} and <= {hi:g}, "
                  f"found {str(v)[:60]!r}")
    return x


def client_id(where, cid):
    t = str(cid)
    if not ID.match(t):
        raise Bad(f"{where}: expected a client id of letters, digits and _ - . :, found {t[:60]!r}")
    return t


def offline_cycle(where, trace):
    """One cycle's offline windows [(a, b)] and its length, from a behave-trace entry."""
    if not isinstance(trace, dict):
        raise Bad(f"{where}: expected a dict with active, inactive and finish_time, found "
                  f"{type(trace).__name__}")
    for k in ("active", "inactive", "finish_time"):
        if k not in trace:
            raise Bad(f"{where}: expected a key {k!r}, found none")
    period = number(f"{where}: finish_time", trace["finish_time"], 0.0, lo_open=True)
    try:
        active, inactive = list(trace["active"]), list(trace["inactive"])
    except TypeError:
        raise Bad(f"{where}: active, inactive: expected lists of times, found "
                  f"{type(trace['active']).__name__}") from None
    if len(active) != len(inactive):
        raise Bad(f"{where}: expected as many active as inactive times, found {len(active)} and "
                  f"{len(inactive)}")
    active = [number(f"{where}: active[{j}]", v, 0.0, period) for j, v in enumerate(active)]
    inactive = [number(f"{where}: inactive[{j}]", v, 0.0, period) for j, v in enumerate(inactive)]
    prev = 0.0
    for j, (a, b) in enumerate(zip(active, inactive)):
        if not prev <= a < b:
            raise Bad(f"{where}: expected online spans in order within the cycle (inactive[j-1] <= "
                      f"active[j] < inactive[j] <= finish_time), found active[{j}] = {a:g}, "
                      f"inactive[{j}] = {b:g} after {prev:g}")
        prev = b
    cycle = []
    if not active:
        return [(0.0, period)], period  # never online in its cycle
    if active[0] > 0:
        cycle.append((0.0, active[0]))
    for j in range(len(active) - 1):
        if active[j + 1] > inactive[j]:
            cycle.append((inactive[j], active[j + 1]))
    if inactive[-1] < period:
        cycle.append((inactive[-1], period))
    return cycle, period


def offline_windows(cycle, period, horizon):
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


def load(path, what):
    try:
        with open(path, "rb") as f:
            d = pickle.load(f)
    except OSError as e:
        raise Bad(f"{path}: expected {what} (a pickle), found a file it cannot read ({e.strerror})")
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file
        raise Bad(f"{path}: expected {what} (a pickle), found {type(e).__name__}: {str(e)[:60]}")
    if not isinstance(d, dict):
        raise Bad(f"{path}: expected {what} (a dict of clients), found {type(d).__name__}")
    return d


def write_atomic(path, text):
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def convert(a):
    horizon = number("--horizon", a.horizon, 0.0, lo_open=True)
    latency = number("--latency", a.latency, 0.0)
    step_samples = number("--step-samples", a.step_samples, 0.0, lo_open=True, hi=1e12)
    update_samples = number("--update-samples", a.update_samples, 0.0, lo_open=True, hi=1e12)
    capacity = load(a.capacity, "a client_device_capacity file")
    behave = load(a.behave, "a client_behave_trace file")
    dev = ["client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s"]
    try:
        ordered = sorted(capacity)
    except TypeError:
        raise Bad(f"{a.capacity}: expected client ids of one kind, found a mix") from None
    for cid in ordered:
        where = f"{a.capacity}: client {str(cid)[:60]!r}"
        name = client_id(where, cid)
        c = capacity[cid]
        if not isinstance(c, dict) or "computation" not in c or "communication" not in c:
            raise Bad(f"{where}: expected a dict with computation and communication, found "
                      f"{str(c)[:60]!r}")
        per_sample = number(f"{where}: computation", c["computation"], 0.0) / 1000.0
        bw = number(f"{where}: communication", c["communication"], 0.0, lo_open=True,
                    hi=1e15) * 1000.0 / 8.0
        step, update = per_sample * step_samples, 2.0 * per_sample * update_samples
        for field, v in (("step time", step), ("update time", update)):
            if v > CLOCK_MAX_S:
                raise Bad(f"{where}: computation: expected a {field} within fedrl's clock "
                          f"({CLOCK_MAX_S:g} s), found {v:g} s")
        dev.append("%s,%.9g,%.9g,%.9g,%.9g,%.9g" % (name, step, update, bw, bw, latency))
    avail = ["client_id,offline_from_s,offline_to_s"]
    skipped = 0
    try:
        ordered = sorted(behave)
    except TypeError:
        raise Bad(f"{a.behave}: expected client ids of one kind, found a mix") from None
    cycles = []
    total = 0
    for cid in ordered:
        if cid not in capacity:
            skipped += 1
            continue
        where = f"{a.behave}: client {str(cid)[:60]!r}"
        cycle, period = offline_cycle(where, behave[cid])
        # Bound the unrolled windows before making them (a tiny finish_time repeats very often).
        total += len(cycle) * math.ceil(horizon / period)
        if total > MAX_WINDOWS:
            raise Bad(f"{where}: finish_time: expected at most {MAX_WINDOWS} windows in all up to "
                      f"--horizon {horizon:g} s, found more ({len(cycle)} per cycle of {period:g} s "
                      "for this client)")
        cycles.append((client_id(where, cid), cycle, period))
    for name, cycle, period in cycles:
        for f, t in offline_windows(cycle, period, horizon):
            avail.append("%s,%.9g,%.9g" % (name, f, t))
    # Only now that everything is converted: the folder and its two files (each atomically).
    try:
        os.makedirs(a.out_dir, exist_ok=True)
        write_atomic(os.path.join(a.out_dir, "devices.csv"), "\n".join(dev) + "\n")
        write_atomic(os.path.join(a.out_dir, "availability.csv"), "\n".join(avail) + "\n")
    except OSError as e:
        raise Bad(f"{a.out_dir}: expected a directory it can write, found {e.strerror}") from None
    if skipped:
        print("%d behave-trace clients without a capacity entry left out" % skipped,
              file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("capacity")
    ap.add_argument("behave")
    ap.add_argument("out_dir")
    ap.add_argument("--horizon", default="604800")
    ap.add_argument("--latency", default="0")
    ap.add_argument("--step-samples", default="1")
    ap.add_argument("--update-samples", default="100")
    a = ap.parse_args()
    try:
        convert(a)
    except Bad as e:
        print(f"convert_fedscale_traces.py: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
