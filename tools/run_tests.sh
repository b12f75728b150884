#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds everything, runs ctest, then the sanitizer jobs (asan:
# the fast tests and the fuzz harnesses under ASan + UBSan; tsan: the threaded tests; tools/run_sanitizers.sh).
# Exits non-zero on any failure; every part runs even when an earlier one failed.
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset host >/dev/null
cmake --build --preset host
failed=()
ctest --preset host || failed+=(host)
bash tools/run_sanitizers.sh || failed+=(sanitizers)
if ((${#failed[@]})); then
  echo "run_tests: failed: ${failed[*]}" >&2
  exit 1
fi
