#!/usr/bin/env bash
# Checks that the C++ sources are formatted with the checked-in .clang-format (clang-format 14, Debian 12).
# Usage: tools/check_format.sh          lists the files that are not formatted; exit 1 if there are any
#        tools/check_format.sh --fix    formats them in place
# Covers the tracked *.cpp, *.hpp and *.h files in firmware/, hal/, sim_host/, tests/ and board_configs/
# (generated code lives in build/, which is not tracked and not covered).
set -euo pipefail
cd "$(dirname "$0")/.."

fix=0
case "${1:-}" in
  --fix) fix=1 ;;
  "") ;;
  *) echo "check_format: unknown argument '$1' (expected --fix or nothing)" >&2; exit 2 ;;
esac

clang_format=${CLANG_FORMAT:-clang-format}
if ! command -v "$clang_format" >/dev/null; then
  echo "check_format: $clang_format not found (tools/setup.sh installs it)" >&2
  exit 2
fi

mapfile -t files < <(git ls-files -- 'firmware/*' 'hal/*' 'sim_host/*' 'tests/*' 'board_configs/*' |
                     grep -E '\.(cpp|hpp|h)$' | grep -v '^build/')
if ((${#files[@]} == 0)); then
  echo "check_format: no C++ files found (run inside the git checkout)" >&2
  exit 2
fi

if ((fix)); then
  "$clang_format" -i --style=file "${files[@]}"
  echo "check_format: formatted ${#files[@]} files"
  exit 0
fi

unformatted=()
for f in "${files[@]}"; do
  if ! "$clang_format" --style=file --dry-run -Werror "$f" >/dev/null 2>&1; then
    unformatted+=("$f")
  fi
done
if ((${#unformatted[@]} > 0)); then
  printf '%s\n' "${unformatted[@]}"
  echo "check_format: ${#unformatted[@]} of ${#files[@]} files not formatted (tools/check_format.sh --fix)" >&2
  exit 1
fi
echo "check_format: ${#files[@]} files formatted"
