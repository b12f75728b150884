#!/usr/bin/env bash
# Runs the libFuzzer harnesses of tests/fuzz (built by the asan preset), one process (one core) each, several
# at a time up to the number of cores, and prints per harness: executions, coverage (cov and ft of libFuzzer's
# last status line) and crashes.
#
# Usage: tools/fuzz.sh [--minutes N | --seconds N] [harness...]     default: 10 minutes each, every harness
#   --build-dir DIR   the asan build folder (default build/asan); configured and the harnesses built unless
#   --no-build        is given
#   --scratch DIR     corpus and artifacts under DIR, the corpus a fresh copy of the seeds, and stop at the first
#                     finding (what the ctest tests fuzz.<harness>.run do)
# By default the corpus grows across runs in build/fuzz-corpus/<harness> (seeded from tests/fuzz/corpus/<harness>,
# which is only read), findings go to build/fuzz-artifacts/<harness>/ (crash-*, leak-*, timeout-*, oom-*) and the
# fuzzer's output to build/fuzz-logs/<harness>.log. After a finding the harness starts again on the same corpus
# until its time is up (at most 20 findings each). Exit status 1 when anything was found, 2 on bad usage.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

all=(fuzz_scenario fuzz_vehicle fuzz_flight_log fuzz_pil_frames fuzz_dds_command)
seconds=600
build_dir=$root/build/asan
build=1
scratch=""
harnesses=()
while (($#)); do
  case "$1" in
    --minutes) seconds=$(($2 * 60)); shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --build-dir) build_dir=$2; shift 2 ;;
    --no-build) build=0; shift ;;
    --scratch) scratch=$2; shift 2 ;;
    -h|--help) sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
((${#harnesses[@]})) || harnesses=("${all[@]}")
for h in "${harnesses[@]}"; do
  [[ " ${all[*]} " == *" $h "* ]] || { echo "fuzz: no harness '$h' (expected one of: ${all[*]})" >&2; exit 2; }
done
[[ $seconds =~ ^[0-9]+$ && $seconds -gt 0 ]] || { echo "fuzz: time must be a whole number > 0" >&2; exit 2; }

if ((build)); then
  cmake --preset asan >/dev/null
  cmake --build "$build_dir" --target "${harnesses[@]}"
fi

# Inputs whose size the TOML harnesses need room for: a file of the fuzz corpus can grow to this.
max_len() {
  case "$1" in
    fuzz_scenario|fuzz_vehicle) echo 65536 ;;
    fuzz_flight_log) echo 32768 ;;
    *) echo 8192 ;;
  esac
}
dict() {
  case "$1" in
    fuzz_scenario|fuzz_vehicle) echo "-dict=$root/tests/fuzz/toml.dict" ;;
  esac
}

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:detect_stack_use_after_return=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

# fuzz_one <harness>: runs it for $seconds, restarting after a finding; writes <log>.summary.
fuzz_one() {
  local h=$1 corpus artifacts log exe
  exe=$build_dir/tests/fuzz/$h
  [[ -x $exe ]] || { echo "fuzz: $exe not built (cmake --build --preset asan --target $h)" >&2; return 2; }
  if [[ -n $scratch ]]; then
    corpus=$scratch/corpus; artifacts=$scratch/artifacts; log=$scratch/fuzz.log
    rm -rf "$scratch"
    mkdir -p "$corpus" "$artifacts"
    cp "$root/tests/fuzz/corpus/$h/"* "$corpus/"
  else
    corpus=$root/build/fuzz-corpus/$h; artifacts=$root/build/fuzz-artifacts/$h; log=$root/build/fuzz-logs/$h.log
    mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
    : >"$log"
  fi
  local seeds=("$root/tests/fuzz/corpus/$h")
  [[ -n $scratch ]] && seeds=()  # the copy in $corpus is all there is to read
  local start now left findings=0 execs=0 cov=- ft=- status=0 run_log
  start=$(date +%s)
  while :; do
    now=$(date +%s); left=$((seconds - (now - start)))
    ((left > 0)) || break
    run_log=$(mktemp)
    set +e
    # The first folder is the corpus libFuzzer writes to; the seeds folder after it is only read.
    "$exe" -max_total_time="$left" -timeout=10 -rss_limit_mb=2048 -max_len="$(max_len "$h")" $(dict "$h") \
      -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" "${seeds[@]}" >"$run_log" 2>&1
    status=$?
    set -e
    cat "$run_log" >>"$log"
    execs=$((execs + $(grep -oP 'stat::number_of_executed_units: \K[0-9]+' "$run_log" | tail -1 || echo 0)))
    local line
    line=$(grep -oP '^#[0-9]+\s+\S+\s+cov: [0-9]+ ft: [0-9]+' "$run_log" | tail -1 || true)
    if [[ -n $line ]]; then
      cov=$(grep -oP 'cov: \K[0-9]+' <<<"$line"); ft=$(grep -oP 'ft: \K[0-9]+' <<<"$line")
    fi
    rm -f "$run_log"
    ((status == 0)) && break
    findings=$((findings + 1))
    [[ -n $scratch ]] && break
    ((findings < 20)) || break
  done
  echo "$h $execs $cov $ft $findings" >"$log.summary"
}

declare -A summary_of=()
running=0
jobs_max=$(nproc)
for h in "${harnesses[@]}"; do
  if [[ -n $scratch ]]; then summary_of[$h]=$scratch/fuzz.log.summary; else summary_of[$h]=$root/build/fuzz-logs/$h.log.summary; fi
  rm -f "${summary_of[$h]}"
  echo "fuzz: $h for ${seconds} s"
  fuzz_one "$h" &
  running=$((running + 1))
  if ((running >= jobs_max)); then
    wait -n || true
    running=$((running - 1))
  fi
done
wait || true

failed=0
printf '%-18s %12s %8s %8s %8s\n' harness executions cov ft findings
for h in "${harnesses[@]}"; do
  if [[ ! -f ${summary_of[$h]} ]]; then
    printf '%-18s %12s\n' "$h" "did not run"; failed=1; continue
  fi
  read -r _ execs cov ft findings <"${summary_of[$h]}"
  printf '%-18s %12s %8s %8s %8s\n' "$h" "$execs" "$cov" "$ft" "$findings"
  ((findings == 0)) || failed=1
done
if ((failed)); then
  if [[ -n $scratch ]]; then
    echo "fuzz: findings in $scratch/artifacts (log: $scratch/fuzz.log):"; ls "$scratch/artifacts"
    grep -m1 -B2 -A25 -E 'ERROR: |runtime error|fuzz finding|==[0-9]+== ' "$scratch/fuzz.log" || true
  else
    echo "fuzz: findings in build/fuzz-artifacts/<harness>/ (logs: build/fuzz-logs/)"
  fi
  exit 1
fi
