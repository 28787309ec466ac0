#!/usr/bin/python3
"""Writes a synthetic device capacity trace and availability trace (fedrl's CSV formats, docs/networks.md
"Device and availability traces") for N clients, from a fixed seed (the same files every time).

    tools/make_traces.py OUT_DIR [--clients 100] [--seed 17] [--day 600]

Writes OUT_DIR/devices.csv and OUT_DIR/availability.csv. The spread:
- compute: step_time_s lognormal, median 2 ms, sigma 0.6 (a 10x spread between the 5th and 95th
  percentile); update_time_s = 10 x step_time_s x lognormal(0, 0.2);
- bandwidth: download log-uniform from 1 to 100 Mbit/s, upload = download x uniform(0.2, 1),
  at least 1 Mbit/s (bytes/s = Mbit/s x 1e6 / 8); latency_s lognormal, median 30 ms, sigma 0.5;
- availability, diurnal over a day of --day seconds of simulated time (compressed: 600 s by
  default, so that a run of a few hundred seconds sees several days; set the scenario's
  network.availability_period to the same value): 10% of the clients are always online; the others
  are offline for a "night" of 25% to 45% of the day starting at a phase drawn uniformly (their
  time zone), split in two windows where it wraps round the day's end, and 30% of them also for a
  short break of 1% to 5% of the day in their daytime.
Standard library only; random.Random(seed) is Python's Mersenne Twister, so the files are the same
on every Python 3.
"""
import argparse
import math
import os
import random


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out_dir")
    ap.add_argument("--clients", type=int, default=100)
    ap.add_argument("--seed", type=int, default=17)
    ap.add_argument("--day", type=float, default=600.0)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    os.makedirs(a.out_dir, exist_ok=True)
    day = a.day
    dev = ["client_id,step_time_s,update_time_s,upload_bytes_per_s,download_bytes_per_s,latency_s"]
    avail = ["client_id,offline_from_s,offline_to_s"]
    for c in range(a.clients):
        cid = "c%05d" % c
        step = math.exp(math.log(0.002) + 0.6 * rng.gauss(0.0, 1.0))
        update = 10.0 * step * math.exp(0.2 * rng.gauss(0.0, 1.0))
        down_mbit = math.exp(rng.uniform(math.log(1.0), math.log(100.0)))
        up_mbit = max(1.0, down_mbit * rng.uniform(0.2, 1.0))
        latency = math.exp(math.log(0.03) + 0.5 * rng.gauss(0.0, 1.0))
        dev.append("%s,%.6g,%.6g,%.6g,%.6g,%.6g" % (cid, step, update, up_mbit * 1e6 / 8,
                                                   down_mbit * 1e6 / 8, latency))
        if rng.random() < 0.10:
            continue
        start = rng.uniform(0.0, day)
        length = day * rng.uniform(0.25, 0.45)
        end = start + length
        windows = []
        if end <= day:
            windows.append((start, end))
        else:
            windows.append((0.0, end - day))
            windows.append((start, day))
        if rng.random() < 0.30:
            # a break in the daytime: [end, start + day) modulo the day, away from the night
            brk = day * rng.uniform(0.01, 0.05)
            at = (end + rng.uniform(0.1, 0.9) * (day - length - brk)) % day
            if at + brk <= day:
                windows.append((at, at + brk))
        for f, t in sorted(windows):
            avail.append("%s,%.3f,%.3f" % (cid, f, t))
    for name, lines in (("devices.csv", dev), ("availability.csv", avail)):
        with open(os.path.join(a.out_dir, name), "w") as f:
            f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
