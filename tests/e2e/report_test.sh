#!/usr/bin/env bash
# The report end to end: a small sweep and a small ComA run, `fedrl report` over them, then checks
# that every figure report.md references is a real PNG, that g(lambda, n) matches its closed
# forms, and that the paper's numbers are quoted. Usage: report_test.sh FEDRL_BINARY SOURCE_DIR
set -u
fedrl=$1
src=$(cd "$2" && pwd)
py=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail=0
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

if ! "$py" -c 'import matplotlib, numpy' 2>"$work/import.err"; then
  echo "FAIL: the report needs matplotlib and numpy for $py" \
       "(Debian: apt-get install python3-matplotlib python3-numpy):"
  cat "$work/import.err"
  exit 1
fi

cd "$src" || exit 1
export FEDRL_DATA=$src
"$fedrl" sweep tests/data/golden/sweep-small.toml --jobs 2 --quiet --out "$work/sweep" >/dev/null ||
  bad "sweep-small failed"
"$fedrl" run tests/data/golden/small.toml --set federation.strategy=coma --set coma.wait_train=60 \
  --set run.baseline=true --quiet --out "$work/coma" >/dev/null || bad "ComA run failed"
"$fedrl" report "$work/sweep" "$work/coma" --out "$work/report" >"$work/stdout" 2>"$work/stderr"
rc=$?
if [[ $rc -ne 0 ]]; then bad "fedrl report exit $rc"; cat "$work/stdout" "$work/stderr"; fi
grep -qF "$work/report/report.md" "$work/stdout" || bad "fedrl report did not print the path"
md=$work/report/report.md
[[ -s $md ]] || { bad "no report.md"; echo "$fail failure(s)"; exit 1; }

# Every referenced figure exists, starts with the PNG signature and is over 1000 bytes.
figs=$(grep -oE '!\[[^]]*\]\([^)]+\)' "$md" | sed -E 's/.*\(([^)]+)\)$/\1/')
nfig=$(printf '%s\n' "$figs" | grep -c . || true)
[[ $nfig -ge 6 ]] || bad "only $nfig figures referenced"
for f in $figs; do
  p=$work/report/$f
  if [[ ! -f $p ]]; then bad "missing figure $f"; continue; fi
  sig=$(head -c 8 "$p" | od -An -tx1 | tr -d ' \n')
  [[ $sig == 89504e470d0a1a0a ]] || bad "$f is not a PNG (signature $sig)"
  [[ $(stat -c %s "$p") -gt 1000 ]] || bad "$f is too small"
done
for want in fig-gk-graph-n.png fig-gk-graph-lambda.png fig-intervals-runs.png; do
  grep -qF "($want)" "$md" || bad "report.md lacks $want"
done

# g(lambda, n) against the closed forms, through the script and through the module directly.
"$py" analysis/report.py --check-g >"$work/g.out" || { bad "report.py --check-g"; cat "$work/g.out"; }
"$py" - <<'PY' || bad "gfunc unit checks"
import sys
sys.path.insert(0, "analysis")
import gfunc
for n in range(3, 21):
    assert abs(gfunc.g(n - 1, n)) < 1e-12, n                 # lambda = n-1: a perfect attack
    for lam in (0.0, 1.0, 2.0, n - 1.0):
        assert abs(gfunc.g(lam, n) - (n - 1 - lam) / n) < 1e-12  # g at alpha = beta = 1/n
        assert abs(gfunc.g(lam, n, alpha=1.0) - 1.0) < 1e-12    # k = 0: alpha = 1, beta = 0
assert abs(gfunc.g_ss(1, 12) - 10 / 12) < 1e-12
assert gfunc.alpha_linear(0, 12, 100) == 1.0 and abs(gfunc.alpha_linear(100, 12, 100) - 1 / 12) < 1e-12
PY

# The paper's numbers are quoted beside ours.
for want in "> 96%" "98%" "99.75%" "99.49%" "0.036" "0.031" "< 10%" "1076" "1042" "1156"; do
  grep -qF -- "$want" "$md" || bad "report.md does not quote the paper's '$want'"
done
# Our numbers come from the inputs: the sweep's p_sa (%) and win ratios appear in the report's
# cells as mean ± the Student-t 95% half-width (aggregate.csv's X_ci95; the mean alone without
# one), followed by "(n = k)" when only k of the seeds gave a value.
n_pm=0
while IFS= read -r v; do
  [[ $v == *±* ]] && n_pm=$((n_pm + 1))
  grep -qF -- "| $v |" "$md" || bad "report.md lacks the sweep's '$v'"
done < <(awk -F, 'function cell(m, scale, f, unit,   mean, ci, n, s) {
                    mean = $h[m "_mean"]; ci = $h[m "_ci95"]; n = $h[m "_n"]
                    if (mean == "") return
                    s = sprintf(f, scale * mean)
                    if (ci != "" && ci + 0 != 0) s = s " ± " sprintf(f, scale * ci)
                    s = s unit
                    if (n + 0 < $h["seeds"] + 0) s = s " (n = " n ")"
                    print s }
                  NR == 1 { for (i = 1; i <= NF; ++i) h[$i] = i; next }
                  { cell("p_sa", 100, "%.2f", "%"); cell("win_ratio", 1, "%.3f", "")
                    cell("baseline_win_ratio", 1, "%.3f", "") }' "$work/sweep/aggregate.csv")
[[ $n_pm -gt 0 ]] || bad "no sweep value with a confidence interval was checked"
# Where only some seeds give a p_sa, the report says how many: the paper's n = 4 Random point.
printf 'scenario = "%s/scenarios/paper/gridworld-adaming.toml"\nseeds = 5\n[grid]\n"federation.n_agents" = [4]\n"adversary.attack" = ["random"]\n' "$src" >"$work/n4.toml"
"$fedrl" sweep "$work/n4.toml" --jobs 2 --quiet --out "$work/n4" >/dev/null || bad "n = 4 sweep failed"
"$fedrl" report "$work/n4" --out "$work/report-n4" >/dev/null 2>&1 || bad "fedrl report n4 failed"
grep -E '^\| attack=random n_agents=4 \|.*\| 5 \| 100\.00% \(n = 1\) \|' "$work/report-n4/report.md" >/dev/null ||
  { bad "report.md does not say n = 1 of 5 seeds for the n = 4 Random p_sa:"; grep 'n_agents=4' "$work/report-n4/report.md"; }

# Detection curves: a hand-made sweep over defense.cusum_h whose figures are worked out by hand.
# h = 5: latencies 10, 20 episodes (0.1, 0.3 s) and one seed that never detects, false alarms 1%,
# 2%, 3%: detected 2/3, medians 15 and 0.20, mean 2.00%. h = 10: 30, 40, 80 (0.5, 0.6, 1.3 s),
# false alarms 0, 0, 0.6%: 3/3, 40, 0.60 (the means would be 50, 0.80), 0.20%.
det=$work/det
"$py" - "$det" <<'PY' || bad "could not write the hand-made detection sweep"
import json, os, sys
out = sys.argv[1]
cells = [("5.0", [(10, 0.1, 0.01), (20, 0.3, 0.02), (None, None, 0.03)]),
         ("10.0", [(30, 0.5, 0.0), (40, 0.6, 0.0), (80, 1.3, 0.006)])]
agg, res = ["config,label,defense.cusum_h,seeds"], ["run,config,label,defense.cusum_h,seed"]
for i, (h, seeds) in enumerate(cells):
    agg.append(f"{i},h{h},{h},{len(seeds)}")
    for s, (le, ls, fa) in enumerate(seeds, 1):
        res.append(f"{len(res) - 1},{i},h{h},{h},{s}")
        run = os.path.join(out, "runs", "c%03d" % i, "seed-%d" % s)
        os.makedirs(run)
        cfg = {"federation": {"strategy": "fedrl", "n_agents": 12}, "env": {"kind": "gridworld"},
               "defense": {"detector": "cusum", "cusum_h": float(h)}, "network": {"model": "ideal"},
               "adversary": {"agents": [0], "attack": ["adaming"], "lambda": [1.0],
                             "start_episode": [1]}}
        d = {"adversaries": [{"agent": 0, "latency_episodes": le, "latency_seconds": ls}],
             "false_alarm_rate": fa}
        json.dump({"config": cfg, "detection": d}, open(os.path.join(run, "summary.json"), "w"))
open(os.path.join(out, "aggregate.csv"), "w").write("\n".join(agg) + "\n")
open(os.path.join(out, "results.csv"), "w").write("\n".join(res) + "\n")
PY
"$fedrl" report "$det" --out "$work/report-det" >/dev/null 2>"$work/stderr" ||
  { bad "fedrl report on the hand-made detection sweep"; cat "$work/stderr"; }
for want in '| cusum | cusum_h = 5.0 | 1 | 2/3 | 15 | 0.20 | 2.00% |' \
            '| cusum | cusum_h = 10.0 | 1 | 3/3 | 40 | 0.60 | 0.20% |' \
            '(fig-detection-curves-det-ideal-network.png)'; do
  grep -qF -- "$want" "$work/report-det/report.md" ||
    { bad "hand-made detection sweep: report.md lacks '$want'"; grep -F '| cusum' "$work/report-det/report.md"; }
done

# The detection benchmark: a hand-made sweep of one cell (ComA's learner, n = 8, one AdAMInG from
# episode 1, sync) and two detectors, 5 seeds. cusum: detected on seeds 1-4 with latencies 10, 20,
# 30, 60 honest episodes (median 25; the mean would be 30), false alarms 0, 0, 1, 1, 2% (mean 0.80%), p_sa 5% each: it
# meets the bar (4 of 5, <= 50, <= 1%, <= 10%). foolsgold: detected on all 5 at 60 episodes: it
# misses the bar on latency. Ranks: cusum 1, foolsgold 2.
bench=$work/bench
"$py" - "$bench" <<'PY' || bad "could not write the hand-made benchmark sweep"
import json, os, sys
out = sys.argv[1]
cells = [("cusum", [10, 20, 30, 60, None], [0.0, 0.0, 0.01, 0.01, 0.02]),
         ("foolsgold", [60] * 5, [0.0] * 5)]
keys = "defense.detector,federation.n_agents,adversary.attack,federation.rounds"
agg, res = [f"config,label,{keys},seeds"], [f"run,config,label,{keys},seed"]
for i, (det, lat, fa) in enumerate(cells):
    agg.append(f"{i},{det},{det},8,adaming,sync,5")
    for s in range(1, 6):
        res.append(f"{len(res) - 1},{i},{det},{det},8,adaming,sync,{s}")
        run = os.path.join(out, "runs", "c%03d" % i, "seed-%d" % s)
        os.makedirs(run)
        cfg = {"federation": {"strategy": "fedrl", "n_agents": 8, "rounds": "sync"},
               "env": {"kind": "gridworld"}, "learner": {"lr": 0.2, "normalize_returns": True},
               "defense": {"detector": det}, "network": {"model": "ideal"},
               "adversary": {"agents": [0], "attack": ["adaming"], "lambda": [1.0],
                             "start_episode": [1]}}
        le = lat[s - 1]
        adv = {"agent": 0, "latency_episodes": le, "latency_rounds": le,
               "latency_seconds": None if le is None else le / 100,
               "detected_seconds": None if le is None else 1.0}
        d = {"adversaries": [adv], "false_alarm_rate": fa[s - 1]}
        json.dump({"config": cfg, "strategy": "fedrl", "p_sa": 0.05, "detection": d},
                  open(os.path.join(run, "summary.json"), "w"))
open(os.path.join(out, "aggregate.csv"), "w").write("\n".join(agg) + "\n")
open(os.path.join(out, "results.csv"), "w").write("\n".join(res) + "\n")
PY
"$fedrl" report "$bench" --out "$work/report-bench" >/dev/null 2>"$work/stderr" ||
  { bad "fedrl report on the hand-made benchmark sweep"; cat "$work/stderr"; }
for want in '| cusum | 1/1 | 80% | 25 | 0.80% (0.80%) |' '| foolsgold | 0/1 | 100% | 60 | 0.00% (0.00%) |' \
            'cusum,coma-learner,n=8 adv=1,adaming,1,sync,5,4,25.0,25.0,0.25,0.008,0.02,0.05,True' \
            '(fig-benchmark-latency-false-alarms-bench.png)'; do
  grep -qF -- "$want" "$work/report-bench/report.md" "$work/report-bench/benchmark-cells-bench.csv" ||
    { bad "hand-made benchmark: the report lacks '$want'"; grep -F '| cusum' "$work/report-bench/report.md"; }
done

# The attack x defense grid. (1) Hand-made sweep outputs whose answers are worked out by hand
# (p_sa; win ratio under attack; the honest twin's win ratio):
#   mean (FedRL): AdAMInG 0.90, 0.08; alie* 0.10, 0.72; twin 0.80
#   median:       AdAMInG 0.20, 0.32; alie* 0.30, 0.28; twin 0.40
#   krum:         AdAMInG 0.40, 0.54; alie* 0.05, 0.85; twin 0.90
# Worst-case p_sa: 90.0% (AdAMInG), 30.0% (alie*), 40.0% (AdAMInG): lowest the median's. Worst-case
# win ratio: 0.080, 0.280, 0.540, so krum ranks 1, median 2, mean 3 (the p_sa order would put the
# median first). Cost: 1.000, 0.40 / 0.80 = 0.500, 0.90 / 0.80 = 1.125. Only the median holds
# AdAMInG to <= 25%.
hand=$work/hand
"$py" - "$hand" <<'PY' || bad "could not write the hand-made grid"
import json, os, sys
out = sys.argv[1]
cells = [("mean", "adaming", "own", 0.90, 0.08, 0.80), ("mean", "alie", "omniscient", 0.10, 0.72, 0.80),
         ("median", "adaming", "own", 0.20, 0.32, 0.40), ("median", "alie", "omniscient", 0.30, 0.28, 0.40),
         ("krum", "adaming", "own", 0.40, 0.54, 0.90), ("krum", "alie", "omniscient", 0.05, 0.85, 0.90)]
stats = ["p_sa", "win_ratio", "baseline_win_ratio"]
agg = ["config,label,defense.aggregator,adversary.attack,seeds," +
       ",".join(f"{m}_mean,{m}_std,{m}_n,{m}_ci95" for m in stats)]
res = ["run,config,label,defense.aggregator,adversary.attack,seed," + ",".join(stats)]
for i, (d, a, k, psa, wr, twin) in enumerate(cells):
    agg.append(f"{i},{d} {a},{d},{a},1," + ",".join(f"{v},0,1," for v in (psa, wr, twin)))
    res.append(f"{i},{i},{d} {a},{d},{a},1,{psa},{wr},{twin}")
    run = os.path.join(out, "runs", "c%03d" % i, "seed-1")
    os.makedirs(run)
    cfg = {"federation": {"strategy": "fedrl", "n_agents": 12}, "env": {"kind": "gridworld"},
           "learner": {"lr": 1.25}, "defense": {"aggregator": d},
           "adversary": {"agents": [0], "attack": [a], "knowledge": [k], "lambda": [1.0]}}
    json.dump({"config": cfg, "p_sa": psa, "win_ratio": wr, "baseline_win_ratio": twin},
              open(os.path.join(run, "summary.json"), "w"))
open(os.path.join(out, "aggregate.csv"), "w").write("\n".join(agg) + "\n")
open(os.path.join(out, "results.csv"), "w").write("\n".join(res) + "\n")
PY
"$fedrl" report "$hand" --out "$work/report-hand" >/dev/null 2>"$work/stderr" ||
  { bad "fedrl report on the hand-made grid"; cat "$work/stderr"; }
hmd=$work/report-hand/report.md
for want in '| mean (FedRL) | 90.0% | 10.0% | 90.0% (AdAMInG) | 0.080 (AdAMInG) | 3 | 0.800 | 1.000 |' \
            '| median | 20.0% | 30.0% | 30.0% (alie*) | 0.280 (alie*) | 2 | 0.400 | 0.500 |' \
            '| krum | 40.0% | 5.0% | 40.0% (AdAMInG) | 0.540 (AdAMInG) | 1 | 0.900 | 1.125 |' \
            'rank 1 (highest worst-case win ratio): krum (0.540, under AdAMInG)' \
            'lowest worst-case p_sa: median (30.00%, under alie*)' \
            'AdAMInG held to p_sa <= 25% on average by: median (20.00%, at most 20.00% over 1 seed(s))' \
            '(fig-grid-hand-adv1.png)'; do
  grep -qF -- "$want" "$hmd" || { bad "hand-made grid: report.md lacks '$want'"; grep -F '| m' "$hmd"; }
done
# The paper's AdAMInG number stands beside the paper's server (the mean) only, not a robust rule.
grep -qE '^\| FedRL \| AdAMInG \| 12 \| 1 \| 98% \| 90\.00% \|.*\| hand: mean adaming \|$' "$hmd" &&
  ! grep -qE 'hand: (median|krum) adaming' "$hmd" || bad "hand-made grid: the paper's table compares robust rules"

# (2) A tiny real grid: 2 defenses x 2 attacks x 2 numbers of adversaries x 2 seeds, the defenses
# and the adversaries as case axes crossed with the attack grid. Every p_sa cell of the report's
# tables, each defense's worst case and its cost are checked against aggregate.csv.
cat >"$work/grid.toml" <<TOML
scenario = "$src/scenarios/paper/gridworld-adaming.toml"
seeds = [1, 2]
[set]
"run.episodes" = 300
"run.eval_episodes" = 20
[grid]
"adversary.attack" = ["adaming", "random"]
[[case]]
axis = "defense"
label = "mean"
"defense.aggregator" = "mean"
[[case]]
axis = "defense"
label = "trimmed_mean"
"defense.aggregator" = "trimmed_mean"
[[case]]
axis = "adversaries"
label = "adv1"
"adversary.agents" = [0]
"defense.f" = 1
[[case]]
axis = "adversaries"
label = "adv2"
"adversary.agents" = [0, 1]
"defense.f" = 2
TOML
"$fedrl" sweep "$work/grid.toml" --jobs 2 --quiet --out "$work/grid" >/dev/null || bad "tiny grid sweep failed"
"$fedrl" report "$work/grid" --out "$work/report-grid" >/dev/null 2>"$work/stderr" ||
  { bad "fedrl report on the tiny grid"; cat "$work/stderr"; }
gmd=$work/report-grid/report.md
for f in fig-grid-grid-adv1.png fig-grid-grid-adv2.png; do
  grep -qF "($f)" "$gmd" || bad "tiny grid: report.md lacks $f"
  sig=$(head -c 8 "$work/report-grid/$f" 2>/dev/null | od -An -tx1 | tr -d ' \n')
  [[ $sig == 89504e470d0a1a0a ]] || bad "tiny grid: $f is not a PNG"
done
"$py" - "$work/grid/aggregate.csv" "$gmd" <<'PY' || bad "tiny grid: the report's tables disagree with aggregate.csv"
import csv, sys
agg, md = list(csv.DictReader(open(sys.argv[1]))), open(sys.argv[2]).read().split("\n")
assert len(agg) == 8, len(agg)


def cell(r, m, scale, f, unit):  # mean ± ci95, and "(n = k)" when k of the seeds gave a value
    if not r[m + "_mean"]:
        return "n/a"
    show = lambda v: "%.3g" % v if abs(v) >= 1e4 else f % v  # the report's rule for large values
    s = show(scale * float(r[m + "_mean"]))
    if r[m + "_ci95"] and float(r[m + "_ci95"]) != 0:
        s += " ± " + show(scale * float(r[m + "_ci95"]))
    s += unit
    if int(r[m + "_n"]) < int(r["seeds"]):
        s += " (n = %s)" % r[m + "_n"]
    return s


def table(panel):  # the rows of the table under "### <panel>", by defense, cells by column name
    i = md.index("### " + panel)
    while not md[i].startswith("| defense |"):
        i += 1
    head = [c.strip() for c in md[i].strip("|").split("|")]
    rows = {}
    for line in md[i + 2:]:
        if not line.startswith("|"):
            break
        cells = [c.strip() for c in line.strip("|").split("|")]
        rows[cells[0]] = dict(zip(head, cells))
    return rows


name = {"adaming": "AdAMInG", "random": "Random"}
defense = {"mean": "mean (FedRL)", "trimmed_mean": "trimmed_mean"}
bad = 0
for panel, agents in (("1 adversary", "[0]"), ("2 adversaries", "[0, 1]")):
    t = table(panel)
    rows = [r for r in agg if r["adversary.agents"] == agents]
    assert len(rows) == 4, (panel, len(rows))
    for r in rows:
        want = cell(r, "p_sa", 100, "%.1f", "%")
        got = t[defense[r["defense.aggregator"]]][name[r["adversary.attack"]]]
        if got != want:
            print(f"{panel}, {r['label']}: table has '{got}', aggregate.csv gives '{want}'")
            bad += 1
    twin = {r["defense.aggregator"]: float(r["baseline_win_ratio_mean"]) for r in rows}
    for d in ("mean", "trimmed_mean"):
        ps = [(float(r["p_sa_mean"]), name[r["adversary.attack"]]) for r in rows
              if r["defense.aggregator"] == d and r["p_sa_mean"]]
        v, a = max(ps, key=lambda x: x[0]) if ps else (None, None)
        want = "n/a" if v is None else "%.1f%% (%s)" % (100 * v, a)
        got = t[defense[d]]["worst case"]
        if not got.startswith(want):
            print(f"{panel}, {d}: worst case '{got}', want '{want}'")
            bad += 1
        wrs = [(float(r["win_ratio_mean"]), name[r["adversary.attack"]]) for r in rows
               if r["defense.aggregator"] == d]
        v, a = min(wrs, key=lambda x: x[0])
        if t[defense[d]]["worst-case win ratio"] != "%.3f (%s)" % (v, a):
            print(f"{panel}, {d}: worst-case win ratio '{t[defense[d]]['worst-case win ratio']}'")
            bad += 1
        want = "%.3f" % (twin[d] / twin["mean"])
        if t[defense[d]]["vs FedRL mean"] != want:
            print(f"{panel}, {d}: cost '{t[defense[d]]['vs FedRL mean']}', want '{want}'")
            bad += 1
sys.exit(1 if bad else 0)
PY

# Bad inputs: exit 2, one message on stderr naming the file (and line, column or key), and no
# report folder (nothing half-written: the figures go to a temporary folder first).
refused() {  # refused NAME WANT DIR...: fedrl report DIR... --out $work/bad-NAME
  local name=$1 want=$2
  shift 2
  local out="$work/bad-$name"
  "$fedrl" report "$@" --out "$out" >"$work/bad.out" 2>"$work/bad.err"
  local rc=$?
  if [[ $rc -ne 2 ]]; then
    bad "report $name: exit $rc, expected 2"
  elif [[ $(wc -l <"$work/bad.err") -ne 1 ]] || ! grep -q '^fedrl: ' "$work/bad.err"; then
    bad "report $name: expected one message on stderr"
  elif ! grep -qF -- "$want" "$work/bad.err"; then
    bad "report $name: the message lacks '$want'"
  elif [[ -e $out ]] || compgen -G "$work/.report-*" >/dev/null; then
    bad "report $name: wrote $out"
  else
    return 0
  fi
  cat "$work/bad.err"
}
broken() {  # broken NAME SRC: a copy of the run or sweep directory SRC as $work/in-NAME
  rm -rf "$work/in-$1"
  cp -r "$2" "$work/in-$1"
  echo "$work/in-$1"
}
d=$(broken json "$work/coma")
printf '{"config": {' >"$d/summary.json"
refused json "$d/summary.json:1:" "$d"
d=$(broken empty "$work/coma")
echo '{}' >"$d/summary.json"
refused empty "$d/summary.json: config: expected an object (the resolved parameters), found nothing" "$d"
d=$(broken no-episodes "$work/coma")
rm "$d/episodes.csv"
refused no-episodes "$d/episodes.csv: expected a file, found nothing (no such file)" "$d"
d=$(broken episodes-text "$work/coma")
sed -i '3s/^\([^,]*\),\([^,]*\),[^,]*,/\1,\2,x1,/' "$d/episodes.csv"
refused episodes-text "$d/episodes.csv:3: return: expected a finite number, empty or null, found \"x1\"" "$d"
d=$(broken agg-nan "$work/sweep")
awk -F, -v OFS=, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "win_ratio_mean") c = i } NR == 2 { $c = "nan" } { print }' \
  "$work/sweep/aggregate.csv" >"$d/aggregate.csv"
refused agg-nan "$d/aggregate.csv:2: win_ratio_mean: expected a finite number, empty or null, found \"nan\"" "$d"
d=$(broken agg-no-seeds "$work/sweep")
cut -d, -f1-2 "$work/sweep/aggregate.csv" >"$d/aggregate.csv"
refused agg-no-seeds "$d/aggregate.csv:1: expected the columns config, label, seeds, found no column \"seeds\"" "$d"
refused neither "$work/in-json/nothing: expected a sweep directory (aggregate.csv) or a run directory" "$work/in-json/nothing"

if [[ $fail -ne 0 ]]; then echo "report test: $fail failure(s)"; exit 1; fi
echo "report test: ok ($nfig figures)"
