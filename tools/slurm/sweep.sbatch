#!/usr/bin/env bash
# A fedrl sweep on a Slurm cluster. As a job array, each task runs one shard: task I of N runs the
# runs whose index is I mod N into OUT, a folder every node sees (a network file system is fine).
# Without an array it is the merge job: it writes OUT/results.csv and aggregate.csv, byte for byte
# those of one machine running the whole sweep, and fails (exit 3, naming them) if runs are missing.
# tools/slurm/submit.sh submits both, the merge after every shard has succeeded.
#
#   sbatch --array=0-$((N - 1)) tools/slurm/sweep.sbatch SWEEP OUT N   # the N shards
#   sbatch --dependency=afterok:JOBID tools/slurm/sweep.sbatch SWEEP OUT   # the merge
#
# N is given, not read from the array, so that one task resubmitted alone (--array=4) is still
# shard 4 of N. FEDRL names the fedrl binary (default: fedrl on PATH). A shard runs its runs on the
# CPUs Slurm gives the task (--cpus-per-task, default 1). A shard killed at any moment loses no
# finished run and leaves no half-written file; resubmitted, it runs only what is missing.
#SBATCH --job-name=fedrl-sweep
#SBATCH --cpus-per-task=1
set -euo pipefail
if [[ $# -lt 2 || $# -gt 3 ]]; then
  echo "usage: sbatch --array=0-(N-1) sweep.sbatch SWEEP OUT N | sbatch sweep.sbatch SWEEP OUT" >&2
  exit 2
fi
sweep=$1
out=$2
fedrl=${FEDRL:-fedrl}
if [[ -n ${SLURM_ARRAY_TASK_ID:-} ]]; then
  [[ $# -eq 3 ]] || { echo "sweep.sbatch: an array task needs N, the number of shards" >&2; exit 2; }
  exec "$fedrl" sweep "$sweep" --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$3" \
    --jobs "${SLURM_CPUS_PER_TASK:-1}"
fi
[[ $# -eq 2 ]] || { echo "sweep.sbatch: N given outside a job array (the merge takes SWEEP OUT)" >&2; exit 2; }
exec "$fedrl" sweep "$sweep" --out "$out" --merge
