#!/usr/bin/env bash
# Cost of one control step on the Cortex-M4F, counted in instructions under QEMU -icount (deterministic):
# builds the netduinoplus2 images and writes build/fw-netduinoplus2/fw_cost.json (tools/fw_cost.py says how).
# Usage: tools/fw_cost.sh            (from the repository root)
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset fw-netduinoplus2 >/dev/null
cmake --build --preset fw-netduinoplus2 --target fw-cost
