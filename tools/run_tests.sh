#!/usr/bin/env bash
# The whole test suite: installs what is missing, builds everything, runs ctest. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."

bash tools/setup.sh
cmake --preset host >/dev/null
cmake --build --preset host
ctest --preset host
