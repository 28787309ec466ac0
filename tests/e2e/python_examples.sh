#!/usr/bin/env bash
# Every script of examples/python/ runs to the end (exit 0) from a scratch folder, and what each
# promises holds: the Python CartPole gives the C++ task's returns, the figure is written.
# Usage: python_examples.sh PYTHON SOURCE_DIR (PYTHONPATH set by ctest).
set -euo pipefail
py=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"
out=$("$py" "$src/examples/python/cartpole_env.py")
echo "$out"
grep -q "same returns in all 313 episodes: True; same final parameters: True" <<<"$out"
out=$("$py" "$src/examples/python/new_detector.py")
echo "$out"
grep -q "decides as the C++ cusum on every seed: True" <<<"$out"
out=$("$py" "$src/examples/python/compare_defenses.py" "$tmp/fig.png")
echo "$out"
[[ -s "$tmp/fig.png" ]]
grep -q "^   mean: p_sa" <<<"$out"
for f in "$src"/examples/python/*.py; do
  case $(basename "$f") in cartpole_env.py | new_detector.py | compare_defenses.py) ;;
    *) echo "python_examples.sh: $f is not run by this test" >&2; exit 1 ;;
  esac
done
echo "python examples: all ran"
