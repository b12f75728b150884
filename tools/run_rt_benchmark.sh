#!/usr/bin/env bash
# Real-time mode figures for the README: the paper scenario paced by CLOCK_MONOTONIC for 60 s at 1 kHz and at
# 4 kHz; each run's summary prints period jitter p50/p99/max, missed deadlines and the task's execution time,
# and its metrics.json holds them under "loop" and "realtime".
# Usage: tools/run_rt_benchmark.sh [seconds]        (default 60; takes twice that)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}

bash tools/setup.sh
cmake --preset host >/dev/null
cmake --build --preset host --target funnel-sim
for rate in 1000 4000; do
  echo "== ${rate} Hz, ${seconds} s, real time"
  ./build/host/sim_host/funnel-sim --scenario sim_host/scenarios/paper.toml --realtime --rate-hz "$rate" \
    --duration "$seconds" --out "runs/realtime_${rate}hz" --force | grep -E 'loop:|real time|histogram|note:|wall time'
done
