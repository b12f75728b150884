#!/usr/bin/env bash
# The sanitizer jobs of the test suite (tools/run_tests.sh runs them after the host tests; docs/testing.md):
#   asan  ASan + UBSan (float-cast-overflow included): the fast tests (labels unit, closed_loop, not slow) and the
#         fuzz harnesses (label fuzz: 30 s each on their seeds, once on each regression input)
#   tsan  ThreadSanitizer: the tests that run our code on several threads (label threads, not slow)
# Each job configures its preset, builds only the targets its tests need and runs `ctest --preset <job>`.
# Usage: tools/run_sanitizers.sh [asan] [tsan]      (default: both). Exit 1 if any job fails.
set -euo pipefail
cd "$(dirname "$0")/.."

# What the tests of each job run: their test binaries and the tools they start.
asan_targets=(test_control test_plant test_config test_mission test_protocol test_fast_powf test_scenario test_output
              test_closed_loop test_replay bench_sitl funnel-sim funnel-replay funnel-pil-decode
              test_campaign test_campaign_flights bench_campaign funnel-campaign
              funnelfc_dds_run funnelfc_pil_run test_security_material test_ulog
              fuzz_scenario fuzz_vehicle fuzz_flight_log fuzz_pil_frames fuzz_dds_command)
tsan_targets=(test_scenario test_closed_loop test_replay test_dds funnel-sim funnel-replay
              funnel-telemetry dds_fake_vehicle test_campaign funnel-campaign)

jobs=("$@")
((${#jobs[@]})) || jobs=(asan tsan)
failed=()
for job in "${jobs[@]}"; do
  case "$job" in
    asan) targets=("${asan_targets[@]}") ;;
    tsan) targets=("${tsan_targets[@]}") ;;
    *) echo "run_sanitizers: unknown job '$job' (expected asan or tsan)" >&2; exit 2 ;;
  esac
  echo "== sanitizer job $job: build"
  start=$(date +%s)
  if ! { cmake --preset "$job" >/dev/null && cmake --build --preset "$job" --target "${targets[@]}"; }; then
    failed+=("$job (build)")
    continue
  fi
  built=$(date +%s)
  echo "== sanitizer job $job: ctest --preset $job"
  status=0
  ctest --preset "$job" || status=$?
  done_at=$(date +%s)
  echo "== sanitizer job $job: build $((built - start)) s, tests $((done_at - built)) s"
  ((status == 0)) || failed+=("$job")
done
if ((${#failed[@]})); then
  echo "run_sanitizers: failed: ${failed[*]}" >&2
  exit 1
fi
