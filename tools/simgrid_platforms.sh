#!/usr/bin/env bash
# Runs a small fedrl scenario on each SimGrid platform file given (e.g. SimGrid's own
# examples/platforms/*.xml): the file's first host is the server, its next two the agents' hosts
# (in document order: <host>, <peer>, and a <cluster>'s prefix + radical + suffix). Prints one
# line per file: ok, or the exit code and fedrl's first message line, then the count that ran.
# Usage: tools/simgrid_platforms.sh [--fedrl BINARY] FILE.xml...
set -u
fedrl=./build/fedrl
if [[ ${1:-} == --fedrl ]]; then fedrl=$2; shift 2; fi
fedrl=$(cd "$(dirname "$fedrl")" && pwd)/$(basename "$fedrl")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
total=0
ran=0
for f in "$@"; do
  total=$((total + 1))
  mapfile -t hosts < <(/usr/bin/python3 - "$f" <<'PY'
import sys, xml.etree.ElementTree as ET
names = []
for e in ET.parse(sys.argv[1]).iter():
    if e.tag in ("host", "peer") and "id" in e.attrib:
        names.append(e.attrib["id"])
    elif e.tag == "cluster":
        for part in e.attrib.get("radical", "").split(","):
            lo, _, hi = part.partition("-")
            for i in range(int(lo), int(hi or lo) + 1):
                names.append(e.attrib.get("prefix", "") + str(i) + e.attrib.get("suffix", ""))
print("\n".join(names[:3]))
PY
)
  while ((${#hosts[@]} < 3 && ${#hosts[@]} > 0)); do hosts+=("${hosts[-1]}"); done
  if ((${#hosts[@]} == 0)); then
    echo "$(basename "$f"): no host found"
    continue
  fi
  cat >"$work/s.toml" <<TOML
[run]
episodes = 5
eval_episodes = 0
[federation]
n_agents = 2
[network]
model = "simgrid"
platform = "$(cd "$(dirname "$f")" && pwd)/$(basename "$f")"
server_host = "${hosts[0]}"
hosts = ["${hosts[1]}", "${hosts[2]}"]
TOML
  # From the scratch folder: a file's <config> may ask SimGrid to write traces in the working one.
  (cd "$work" && timeout 60 "$fedrl" run "$work/s.toml" --out "$work/out" --quiet >/dev/null 2>"$work/err")
  rc=$?
  if [[ $rc -eq 0 ]]; then
    ran=$((ran + 1))
    echo "$(basename "$f"): ok"
  else
    echo "$(basename "$f"): exit $rc: $(grep -v '^\s*$' "$work/err" | head -1 | cut -c1-200)"
  fi
  rm -rf "$work/out"
done
echo "ran: $ran of $total"
