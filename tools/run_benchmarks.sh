#!/usr/bin/env bash
# Benchmarks behind the README's figures: control-chain step, plant period, CSV row, the 80 s closed loop.
# Usage: tools/run_benchmarks.sh [extra Google Benchmark flags]
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset host >/dev/null
cmake --build --preset host --target bench_sitl
./build/host/tests/benchmarks/bench_sitl --benchmark_repetitions=5 --benchmark_report_aggregates_only=true "$@"
