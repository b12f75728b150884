#!/usr/bin/env bash
# Runs clang-tidy 14 (Debian 12) with the checked-in .clang-tidy over the firmware/, hal/ and sim_host/ sources
# of the host build, two files at a time. Exit 1 on any finding (WarningsAsErrors), 2 when it cannot run.
# Usage: tools/run_tidy.sh [BUILD_DIR]     BUILD_DIR holds compile_commands.json (default build/host; the
#                                          host preset exports it). Headers are checked through the sources.
# Generated code (Fast DDS types under BUILD_DIR) and the tests are left out. hal/stm32 and firmware/app are
# only cross-compiled, so they are not in the host database.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$(cd "${1:-$root/build/host}" 2>/dev/null && pwd) || { echo "run_tidy: no build folder ${1:-build/host}" >&2; exit 2; }
db=$build/compile_commands.json
jobs=${TIDY_JOBS:-2}

clang_tidy=${CLANG_TIDY:-clang-tidy}
if ! command -v "$clang_tidy" >/dev/null; then
  echo "run_tidy: $clang_tidy not found (tools/setup.sh installs it)" >&2
  exit 2
fi
if [[ ! -f $db ]]; then
  echo "run_tidy: $db not found (cmake --preset host exports it)" >&2
  exit 2
fi

# The database's sources under firmware/, hal/ and sim_host/ of this checkout, not under the build folder.
mapfile -t files < <(/usr/bin/python3 - "$db" "$root" "$build" <<'PY'
import json, os, sys
db, root, build = sys.argv[1:]
seen = set()
for entry in json.load(open(db)):
    f = os.path.normpath(os.path.join(entry["directory"], entry["file"]))
    if f.startswith(build + os.sep) or f in seen:
        continue
    rel = os.path.relpath(f, root)
    if rel.split(os.sep)[0] in ("firmware", "hal", "sim_host"):
        seen.add(f)
        print(f)
PY
)
if ((${#files[@]} == 0)); then
  echo "run_tidy: no firmware/, hal/ or sim_host/ sources in $db" >&2
  exit 2
fi

# The host build's flags are g++ 12's: clang does not know some and ignores -fno-fat-lto-objects, which -Werror
# would turn into errors of their own.
args=(-p "$build" --quiet "--header-filter=^$root/(firmware|hal|sim_host)/"
      --extra-arg=-Wno-unknown-warning-option --extra-arg=-Wno-ignored-optimization-argument)

echo "run_tidy: ${#files[@]} files, $jobs at a time"
start=$SECONDS
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# Each file's output is collected and printed whole, so that two parallel files do not interleave.
set +e
printf '%s\0' "${files[@]}" |
  xargs -0 -P "$jobs" -n 1 sh -c 'out=$("$0" "$@" 2>&1); rc=$?; printf "%s\n" "$out" | grep -v -E "^[0-9]+ warnings? (and [0-9]+ errors? )?generated\.$|^Suppressed [0-9]+ warnings|^Use -header-filter|^$"; for f; do :; done; [ $rc -eq 0 ] || echo "run_tidy: FAILED $f"; exit 0' \
    "$clang_tidy" "${args[@]}" | tee "$log"
set -e
failed=$(grep -c '^run_tidy: FAILED ' "$log" || true)
elapsed=$((SECONDS - start))
if ((failed > 0)); then
  echo "run_tidy: findings in $failed of ${#files[@]} files (${elapsed} s)" >&2
  exit 1
fi
echo "run_tidy: ${#files[@]} files clean (${elapsed} s)"
