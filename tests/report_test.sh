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
"$fedrl" sweep tests/golden/sweep-small.toml --jobs 2 --quiet --out "$work/sweep" >/dev/null ||
  bad "sweep-small failed"
"$fedrl" run tests/golden/small.toml --set federation.strategy=coma --set coma.wait_train=60 \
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

if [[ $fail -ne 0 ]]; then echo "report test: $fail failure(s)"; exit 1; fi
echo "report test: ok ($nfig figures)"
