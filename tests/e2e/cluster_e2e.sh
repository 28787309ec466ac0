#!/usr/bin/env bash
# End-to-end tests of one sweep spread over tasks (fedrl sweep --shard I/N, --merge), against a
# real batch system: compared byte for byte with one machine's --jobs 2 run, and a task killed
# mid-run then resubmitted completes the sweep with no broken row.
#   slurm:    munged, slurmctld and slurmd started here from a generated one-node slurm.conf
#             (private socket, ports, state and logs in the scratch folder), the sweep submitted by
#             tools/slurm/submit.sh as an array of 3 tasks and a dependent merge job; the daemons
#             are stopped by their process ids at exit, also on failure.
#   parallel: GNU parallel on localhost (--sshloginfile, --joblog, --resume, --resume-failed).
# Installs what is missing (slurm-wlm and munge, or parallel) through tools/setup.sh (root or sudo).
# Every wait has a timeout, and the daemons live at most 900 s (ctest's timeout of this test) even if
# this script is killed. Usage: cluster_e2e.sh slurm|parallel FEDRL_BINARY SOURCE_DIR
set -u
mode=$1
fedrl=$(cd "$(dirname "$2")" && pwd)/$(basename "$2")
src=$(cd "$3" && pwd)
source "$(dirname "$0")/e2e_common.sh"
started=()  # process ids of the daemons this script started
cleanup() {
  if [[ $mode == slurm && ${#started[@]} -gt 0 ]]; then
    timeout 10 scancel --quiet --user="$(id -un)" 2>/dev/null  # our controller's jobs only (private conf)
    for ((k = ${#started[@]} - 1; k >= 0; k--)); do
      kill "${started[k]}" 2>/dev/null
      for _ in $(seq 50); do kill -0 "${started[k]}" 2>/dev/null || break; sleep 0.1; done
      kill -9 "${started[k]}" 2>/dev/null
      wait "${started[k]}" 2>/dev/null
    done
  fi
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP
die() { bad "$*"; echo "$mode e2e: $pass passed, $fail failed"; exit 1; }
cd "$src" || exit 1

case $mode in
  slurm) bash tools/setup.sh slurm-wlm munge >"$work/setup.log" 2>&1 || { cat "$work/setup.log"; die "installing slurm-wlm and munge"; } ;;
  parallel) bash tools/setup.sh parallel >"$work/setup.log" 2>&1 || { cat "$work/setup.log"; die "installing parallel"; } ;;
  *) echo "usage: cluster_e2e.sh slurm|parallel FEDRL_BINARY SOURCE_DIR" >&2; exit 2 ;;
esac

# The sweep: 3 configurations x 2 seeds = 6 runs, each with its honest twin. Shard I of 3 holds
# runs I and I + 3: a configuration and seed 1 + I mod 2, then another and the other seed, so
# every shard needs both twins (each seed's twin is shared by runs of three shards) and each
# shard's second run takes long enough (about a second) to be killed in.
cat >"$work/sweep.toml" <<TOML
scenario = "$src/tests/data/golden/small.toml"
seeds = [1, 2]
[set]
"run.baseline" = true
"run.episodes" = 15000
[grid]
"adversary.agents" = [[0], [1], [2]]
TOML
sweep=$work/sweep.toml
for i in 0 1 2; do
  "$fedrl" sweep "$sweep" --list --shard $i/3 --out "$work/none" | tail -n +2 | cut -f3 | tr '\n' ' '
done >"$work/seeds"
[[ $(cat "$work/seeds") == "1 2 2 1 1 2 " ]] && ok || die "the sweep's shards are not as described: $(cat "$work/seeds")"
"$fedrl" sweep "$sweep" --jobs 2 --out "$work/local" --quiet >/dev/null 2>"$work/stderr" || { cat "$work/stderr"; die "local --jobs 2 sweep"; }
[[ $(wc -l <"$work/local/results.csv") -eq 7 ]] && ok || die "local results.csv: expected 6 rows"

# same_tables DIR WHAT: DIR's tables are byte for byte the local run's.
same_tables() {
  cmp -s "$1/results.csv" "$work/local/results.csv" && cmp -s "$1/aggregate.csv" "$work/local/aggregate.csv" &&
    ok || bad "$2: tables differ from the local --jobs 2 run's"
}
# rows_whole DIR: every row.csv there has a header and one row of as many fields, and none is empty.
rows_whole() {
  local f
  for f in $(find "$1/runs" -name row.csv); do
    awk -F, 'NR==1{n=NF} END{exit !(NR==2 && NF==n && n>10)}' "$f" || return 1
  done
}
# killed_midrun DIR WHAT: after killing shard 1 mid-run, its first run (1) is there, its second (4)
# is not, nothing is broken, and --merge refuses with exit 3 naming run 4, writing no table.
killed_midrun() {
  local d=$1
  [[ -f $d/runs/c000/seed-2/row.csv ]] || { bad "$2: shard 1's first run is missing"; return 1; }
  [[ ! -e $d/runs/c002/seed-1/row.csv ]] || { bad "$2: shard 1 finished before it was killed (the test proves nothing)"; return 1; }
  rows_whole "$d" && ok || bad "$2: a broken row.csv"
  "$fedrl" sweep "$sweep" --merge --out "$d" >/dev/null 2>"$work/stderr"
  local rc=$?
  [[ $rc -eq 3 && ! -e $d/results.csv ]] && grep -q "^  run 4 (c002 seed 1, agents=\[2\]): no row.csv" "$work/stderr" &&
    [[ $(grep -c '^  run ' "$work/stderr") -eq 1 ]] && ok || { bad "$2: --merge with run 4 missing: exit $rc"; cat "$work/stderr"; }
}
# wait_for FILE SECONDS: until FILE exists.
wait_for() {
  local t
  for ((t = 0; t < $2 * 20; t++)); do [[ -e $1 ]] && return 0; sleep 0.05; done
  return 1
}

if [[ $mode == slurm ]]; then
  # A one-node Slurm of our own: munged on a private socket with a fresh key, free ports.
  sl=$work/slurm
  mkdir -p "$sl/munge" "$sl/state" "$sl/spool" "$sl/log"
  chmod 700 "$sl/munge"
  mungekey --create --keyfile="$sl/munge/munge.key" || die "mungekey"
  timeout 900 munged --foreground --force --socket="$sl/munge/socket" --key-file="$sl/munge/munge.key" \
    --pid-file="$sl/munge/munged.pid" --seed-file="$sl/munge/seed" --log-file="$sl/log/munged.log" \
    >"$sl/log/munged.out" 2>&1 &
  started+=($!)
  wait_for "$sl/munge/socket" 10 || { cat "$sl/log/munged.out"; die "munged did not start"; }
  read -r ctld_port d_port < <(/usr/bin/python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')
  host=$(hostname -s)
  export SLURM_CONF=$sl/slurm.conf
  cat >"$SLURM_CONF" <<CONF
ClusterName=fedrl-e2e
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sl/munge/socket
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
StateSaveLocation=$sl/state
SlurmdSpoolDir=$sl/spool
SlurmctldPidFile=$sl/slurmctld.pid
SlurmdPidFile=$sl/slurmd.pid
SlurmctldLogFile=$sl/log/slurmctld.log
SlurmdLogFile=$sl/log/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
KillWait=2
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=e2e Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  timeout 900 slurmctld -D -c -f "$SLURM_CONF" >"$sl/log/slurmctld.out" 2>&1 &
  started+=($!)
  timeout 900 slurmd -D -f "$SLURM_CONF" >"$sl/log/slurmd.out" 2>&1 &
  started+=($!)
  for _ in $(seq 60); do
    [[ $(sinfo -h -o %t 2>/dev/null) == idle ]] && break
    sleep 0.5
  done
  if [[ $(sinfo -h -o %t 2>/dev/null) != idle ]]; then
    echo "--- slurmctld:"; tail -20 "$sl/log/slurmctld.out" "$sl/log/slurmctld.log"
    echo "--- slurmd:"; tail -20 "$sl/log/slurmd.out" "$sl/log/slurmd.log"
    die "the one-node Slurm did not come up (sinfo: $(sinfo -h -o %t 2>&1))"
  fi
  ok
  # wait_jobs SECONDS JOBID...: until none is pending or running.
  wait_jobs() {
    local limit=$1 t
    shift
    local ids
    ids=$(IFS=,; echo "$*")
    for ((t = 0; t < limit * 5; t++)); do
      [[ -z $(squeue -h -j "$ids" 2>/dev/null) ]] && return 0
      sleep 0.2
    done
    squeue -j "$ids"
    return 1
  }
  # states JOBID: the JobState of the job or of every task of an array, sorted, one line.
  states() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | sort | tr '\n' ' '; }

  # The sweep as an array of 3 tasks and a merge job after them.
  read -r array merge < <(tools/slurm/submit.sh --fedrl "$fedrl" "$sweep" 3 "$work/sl-a" 2>"$work/stderr") ||
    { cat "$work/stderr"; die "submit.sh"; }
  wait_jobs 120 "$array" "$merge" || die "the array and merge jobs did not finish in 120 s"
  [[ $(states "$array") == "JobState=COMPLETED JobState=COMPLETED JobState=COMPLETED " ]] && ok ||
    { bad "array job: $(states "$array")"; cat "$work"/sl-a/slurm/shard-*; }
  [[ $(states "$merge") == "JobState=COMPLETED " ]] && ok || { bad "merge job: $(states "$merge")"; cat "$work"/sl-a/slurm/merge-*; }
  same_tables "$work/sl-a" "Slurm array + merge job"
  grep -q "^  agents=\[2\]  " "$work"/sl-a/slurm/merge-"$merge".out && ok || bad "the merge job's log lacks the table"

  # Shard 1 cancelled mid-run (after its first run, during its second): the merge job is never
  # started; resubmitting task 1 alone runs only the missing run, and its merge gives the tables.
  read -r array merge < <(tools/slurm/submit.sh --fedrl "$fedrl" "$sweep" 3 "$work/sl-b" 2>"$work/stderr") ||
    { cat "$work/stderr"; die "submit.sh"; }
  wait_for "$work/sl-b/runs/c000/seed-2/row.csv" 120 || die "shard 1's first run did not finish in 120 s"
  scancel "${array}_1"
  wait_jobs 120 "$array" "$merge" || die "the array and merge jobs did not finish in 120 s"
  [[ $(states "${array}_1") == "JobState=CANCELLED " && $(states "$merge") == "JobState=CANCELLED " ]] && ok ||
    bad "after scancel of task 1: task 1 $(states "${array}_1"), merge $(states "$merge")"
  killed_midrun "$work/sl-b" "Slurm task 1 cancelled"
  read -r array merge < <(tools/slurm/submit.sh --tasks 1 --fedrl "$fedrl" "$sweep" 3 "$work/sl-b" 2>"$work/stderr") ||
    { cat "$work/stderr"; die "submit.sh --tasks 1"; }
  wait_jobs 120 "$array" "$merge" || die "the resubmitted task and merge did not finish in 120 s"
  [[ $(states "$array") == "JobState=COMPLETED " && $(states "$merge") == "JobState=COMPLETED " ]] && ok ||
    bad "resubmitted: task 1 $(states "$array"), merge $(states "$merge")"
  grep -q "shard 1/3: 2 of 6 runs, 1 to run, 1 reused" "$work"/sl-b/slurm/shard-"$array"_1.out && ok || bad "the resubmitted task did not reuse run 1"
  same_tables "$work/sl-b" "Slurm task killed and resubmitted"
fi

if [[ $mode == parallel ]]; then
  # GNU parallel over an ssh login file; ":" is this machine without ssh (a cluster lists
  # "CORES/host" lines and needs the folder shared at the same path).
  echo ":" >"$work/hosts"
  # shard.sh I: shard I of 3, its process id in pid-I (to kill it).
  cat >"$work/shard.sh" <<SH
#!/usr/bin/env bash
echo \$\$ >"\$2/pid-\$1"
exec "$fedrl" sweep "$sweep" --shard "\$1/3" --jobs 1 --out "\$2" --quiet
SH
  chmod +x "$work/shard.sh"
  par() { timeout 120 parallel --will-cite --jobs 2 --sshloginfile "$work/hosts" "$@"; }
  mkdir -p "$work/pa"
  par --joblog "$work/pa.log" "$work/shard.sh" {} "$work/pa" ::: 0 1 2 || die "parallel: exit $?"
  "$fedrl" sweep "$sweep" --merge --out "$work/pa" --quiet >/dev/null 2>"$work/stderr" || { cat "$work/stderr"; bad "parallel: --merge"; }
  same_tables "$work/pa" "GNU parallel"
  # --resume: every shard is in the job log, nothing runs again.
  par --joblog "$work/pa.log" --resume "$work/shard.sh" {} "$work/pa" ::: 0 1 2 && [[ $(wc -l <"$work/pa.log") -eq 4 ]] && ok ||
    bad "parallel --resume ran shards again: $(cat "$work/pa.log")"

  # Shard 1 killed mid-run; --resume-failed reruns only it, which runs only the missing run.
  mkdir -p "$work/pb"
  par --joblog "$work/pb.log" "$work/shard.sh" {} "$work/pb" ::: 0 1 2 &
  ppid=$!
  if wait_for "$work/pb/runs/c000/seed-2/row.csv" 120 && wait_for "$work/pb/pid-1" 10; then
    kill -9 "$(cat "$work/pb/pid-1")"
  fi
  wait $ppid
  rc=$?
  [[ $rc -eq 1 ]] && awk -F'\t' 'NR>1 && $NF ~ /shard.sh 1 / {found=1; if ($8 != 9) exit 1} END{exit !found}' "$work/pb.log" && ok ||
    { bad "parallel: exit $rc, the job log should show shard 1 killed (signal 9)"; cat "$work/pb.log"; }
  killed_midrun "$work/pb" "parallel shard 1 killed"
  par --joblog "$work/pb.log" --resume-failed "$work/shard.sh" {} "$work/pb" ::: 0 1 2 || bad "parallel --resume-failed: exit $?"
  [[ $(wc -l <"$work/pb.log") -eq 5 && $(tail -1 "$work/pb.log" | cut -f7,8) == "0	0" ]] && ok || { bad "parallel --resume-failed did not rerun shard 1 alone"; cat "$work/pb.log"; }
  "$fedrl" sweep "$sweep" --merge --out "$work/pb" --quiet >/dev/null 2>"$work/stderr" || { cat "$work/stderr"; bad "parallel: --merge after --resume-failed"; }
  same_tables "$work/pb" "GNU parallel shard killed and resumed"
fi

echo "$mode e2e: $pass passed, $fail failed"
[[ $fail -eq 0 ]]
