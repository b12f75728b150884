#!/usr/bin/env bash
# The realism ladder: the paper run with one realism step added at a time (IMU noise, fix latency, motor lag, rigid
# body, mismatch, RTK), once with the paper's settings and once with the realistic vehicle's, flown from
# sim_host/scenarios/realism/ and tabled from each run's metrics.json into <folder>/ladder.md.
# Usage: tools/realism_ladder.sh [folder]        (default: runs/realism)
# Each run goes to <folder>/<scenario>/ (metrics.json only: --no-csv --no-ulog) and replaces the ladder's own
# earlier run of that scenario; nothing else in the folder is touched. FUNNEL_SIM=<binary> flies with that
# funnel-sim instead of building build/host's.
set -euo pipefail
cd "$(dirname "$0")/.."
if (($# > 1)); then
  echo "realism_ladder: expected at most one argument, the output folder (usage: tools/realism_ladder.sh [folder])" >&2
  exit 2
fi
out=${1:-runs/realism}

if [[ -n ${FUNNEL_SIM:-} ]]; then
  sim=$FUNNEL_SIM
  if [[ ! -x $sim ]]; then
    echo "realism_ladder: FUNNEL_SIM=$sim is not an executable file (expected a funnel-sim binary)" >&2
    exit 2
  fi
else
  bash tools/setup.sh
  cmake --preset host >/dev/null
  cmake --build --preset host --target funnel-sim
  sim=./build/host/sim_host/funnel-sim
fi

mapfile -t scenarios < <(/usr/bin/python3 tools/ladder_table.py --list)
mkdir -p "$out"
for stem in "${scenarios[@]}"; do
  "$sim" --scenario "sim_host/scenarios/realism/$stem.toml" --out "$out/$stem" --force --no-csv --no-ulog \
    >/dev/null
  echo "realism_ladder: flew $stem"
done
/usr/bin/python3 tools/ladder_table.py "$out" --command "bash tools/realism_ladder.sh${1:+ $1}"
echo "realism_ladder: wrote $out/ladder.md"
