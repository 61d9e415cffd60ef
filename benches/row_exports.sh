#!/usr/bin/env bash
# The RHTP row exports against a base binary, alternating (issue 13).
#
#   benches/row_exports.sh BASE_COVERTOUR [NEW_COVERTOUR] [LIMIT]
#
# Exports ../shared/refdata/rows/row-{10,20,30,50}.rhtp with `rhtp export`
# into $ROWS (default /tmp/rows) unless they are there, then solves each with
# the base and the new binary in turn (`covertour solve FILE --time-limit
# LIMIT --json`, LIMIT default 60) under /usr/bin/time, and prints one line
# per run: status, objective, bound, gap, wall and CPU seconds, peak memory.
# On a shared machine compare CPU time.
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: benches/row_exports.sh BASE_COVERTOUR [NEW_COVERTOUR] [LIMIT]}
new=${2:-target/release/covertour}
limit=${3:-60}
rows=${ROWS:-/tmp/rows}
mkdir -p "$rows"
for count in 10 20 30 50; do
  file="$rows/row-$count.json"
  [ -f "$file" ] || target/release/rhtp export "../shared/refdata/rows/row-$count.rhtp" -o "$file"
  for which in base new; do
    binary=$base
    [ "$which" = new ] && binary=$new
    json=$(mktemp)
    timing=$( { /usr/bin/time -f "%e %U %M" "$binary" solve "$file" --time-limit "$limit" --json > "$json"; } 2>&1 | tail -1)
    python3 - "$json" "row-$count" "$which" "$timing" <<'PY'
import json, sys
solution = json.load(open(sys.argv[1]))
wall, cpu, kilobytes = sys.argv[4].split()
print(f"{sys.argv[2]:7} {sys.argv[3]:4} {solution['status']:10} objective {solution['objective']:.6f} "
      f"bound {solution['bound']:.6f} gap {100 * solution['gap']:.2f} % "
      f"wall {wall} s cpu {cpu} s {int(kilobytes) // 1024} MiB")
PY
    rm -f "$json"
  done
done
