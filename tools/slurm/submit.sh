#!/usr/bin/env bash
# Submits a fedrl sweep to Slurm as a job array of N shards (tools/slurm/sweep.sbatch) and a merge
# job that runs once every shard has succeeded (afterok; if a shard fails or is cancelled the merge
# is removed: resubmit that shard with --tasks). Prints "ARRAY_JOBID MERGE_JOBID" on stdout.
#
# usage: tools/slurm/submit.sh [--tasks LIST] [--fedrl BINARY] SWEEP N [OUT] [-- SBATCH_OPTION...]
#   N       the number of shards (array tasks); task I runs the runs whose index is I mod N
#   OUT     the sweep's folder, seen by every node (default: runs/<sweep name>); logs in OUT/slurm/
#   --tasks the array tasks to submit, in sbatch --array syntax (default: 0-(N-1)); "3,5" resubmits
#           tasks 3 and 5 (with a new merge), "0-99%10" runs at most 10 at once
#   --fedrl the fedrl binary every node runs (default: $FEDRL, else fedrl on PATH)
#   options after -- go to both sbatch calls (e.g. --partition=P --time=2:00:00 --cpus-per-task=4)
set -euo pipefail
usage() {
  sed -n 's/^# \{0,1\}//; 6,12p' "$0" >&2
  exit 2
}
here=$(cd "$(dirname "$0")" && pwd)
tasks=""
fedrl=${FEDRL:-}
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --tasks) [[ $# -ge 2 ]] || usage; tasks=$2; shift 2 ;;
    --fedrl) [[ $# -ge 2 ]] || usage; fedrl=$2; shift 2 ;;
    --) shift; break ;;
    -*) usage ;;
    *) args+=("$1"); shift ;;
  esac
done
[[ ${#args[@]} -eq 2 || ${#args[@]} -eq 3 ]] || usage
sweep=${args[0]}
n=${args[1]}
[[ $n =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: N: expected a number of shards >= 1, found '$n'" >&2; exit 2; }
[[ -f $sweep ]] || { echo "submit.sh: $sweep: no such sweep file" >&2; exit 2; }
out=${args[2]:-runs/$(basename "$sweep" .toml)}
[[ -n $fedrl ]] || fedrl=$(command -v fedrl) || { echo "submit.sh: no fedrl on PATH (give --fedrl)" >&2; exit 2; }
fedrl=$(cd "$(dirname "$fedrl")" && pwd)/$(basename "$fedrl")
[[ -x $fedrl ]] || { echo "submit.sh: $fedrl is not executable" >&2; exit 2; }
# Absolute paths: the jobs may start in another folder (--chdir).
sweep=$(cd "$(dirname "$sweep")" && pwd)/$(basename "$sweep")
# A bad sweep file is refused here, before anything is written or queued (fedrl's message, exit 2).
"$fedrl" sweep "$sweep" --out "$out" --list >/dev/null
mkdir -p "$out/slurm"
out=$(cd "$out" && pwd)
[[ -n $tasks ]] || tasks=0-$((n - 1))
array=$(sbatch --parsable --array="$tasks" --export="ALL,FEDRL=$fedrl" \
  --output="$out/slurm/shard-%A_%a.out" "$@" "$here/sweep.sbatch" "$sweep" "$out" "$n")
array=${array%%;*}
merge=$(sbatch --parsable --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --export="ALL,FEDRL=$fedrl" --output="$out/slurm/merge-%j.out" "$@" \
  "$here/sweep.sbatch" "$sweep" "$out")
merge=${merge%%;*}
echo "submit.sh: job $array: tasks $tasks of $n shards of $sweep into $out; job $merge merges after" >&2
echo "$array $merge"
