#!/usr/bin/env bash
# Fuzzes every input jointdq parses itself with libFuzzer (fuzz/, one harness per input; clang,
# AddressSanitizer + UndefinedBehaviorSanitizer + LeakSanitizer) and prints a table per harness:
# executions, seconds, crashes, hangs, leaks, out-of-memory, peak RSS and corpus size.
#
#   bash bench/fuzz.sh                      # every harness, 10^6 executions each
#   bash bench/fuzz.sh --seconds 20         # every harness for 20 s each
#   bash bench/fuzz.sh --runs 20000 --seed 1   # what CI runs: the same inputs on every machine
#   bash bench/fuzz.sh --runs 100000 ply_fuzz manifest_fuzz
#
# Each harness starts from the committed seeds (fuzz/corpus/NAME) and first replays the inputs
# that once broke it (fuzz/regressions/NAME, every one fixed since); the corpus it grows and any
# new finding (crash-*, leak-*, timeout-*, oom-*: the input that does it) go to
# out/fuzz/NAME/ (FUZZ_WORK overrides out/fuzz). A hang is an input that takes over 10 s;
# out-of-memory is over 2 GB of RSS.
# The build is build-fuzz (configured here with clang++ when missing; JOINTDQ_FUZZ=ON,
# JOINTDQ_SEGMENT=OFF). Exits non-zero when any harness had a finding.
set -euo pipefail
cd "$(dirname "$0")/.."
limit=(-runs=1000000)
seed=()
harnesses=()
while (($#)); do
  case "$1" in
    --runs) limit=(-runs="$2"); shift 2 ;;
    --seconds) limit=(-max_total_time="$2"); shift 2 ;;
    --seed) seed=(-seed="$2"); shift 2 ;;
    -h | --help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    *) harnesses+=("$1"); shift ;;
  esac
done
all=$(sed -n 's/^  \([a-z_]*_fuzz\) .*/\1/p' fuzz/CMakeLists.txt)
if ((${#harnesses[@]} == 0)); then read -r -a harnesses <<<"$(echo $all)"; fi
for h in "${harnesses[@]}"; do
  grep -qx "$h" <<<"$all" || { echo "fuzz.sh: no harness $h (known: $(echo $all))" >&2; exit 2; }
done

build=${BUILD:-build-fuzz}
if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
    -DJOINTDQ_FUZZ=ON -DJOINTDQ_SEGMENT=OFF \
    -DJOINTDQ_BUILD_TESTS=OFF -DJOINTDQ_BUILD_BENCH=OFF >/dev/null
fi
cmake --build "$build" -j "$(nproc)" --target "${harnesses[@]}"

dict_of() {
  case "$1" in
    ply_fuzz) echo fuzz/dict/ply.dict ;;
    obj_fuzz) echo fuzz/dict/obj.dict ;;
    manifest_fuzz) echo fuzz/dict/csv.dict ;;
    exif_fuzz | history_fuzz) ;;
    *) echo fuzz/dict/json.dict ;;
  esac
}

# OpenCV's camera backends probe devices when a file fails to open; files never need them.
export OPENCV_VIDEOIO_PRIORITY_GSTREAMER=0 OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0
export ASAN_OPTIONS=detect_leaks=1 LSAN_OPTIONS=suppressions=$PWD/scripts/lsan.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=0
rows=()
for h in "${harnesses[@]}"; do
  name=${h%_fuzz}
  work=${FUZZ_WORK:-out/fuzz}/$h
  mkdir -p "$work/corpus"
  rm -f "$work"/crash-* "$work"/leak-* "$work"/timeout-* "$work"/oom-*
  log=$work/log.txt
  : >"$log"
  status=ok
  if [ -d "fuzz/regressions/$name" ] && [ -n "$(ls -A "fuzz/regressions/$name")" ]; then
    if ! "$build/fuzz/$h" -timeout=10 -rss_limit_mb=2048 "fuzz/regressions/$name"/* >>"$log" 2>&1; then
      status="regression failed"
    fi
  fi
  dict=$(dict_of "$h")
  start=$(date +%s.%N)
  if [ "$status" = ok ]; then
    "$build/fuzz/$h" "${limit[@]}" "${seed[@]}" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      ${dict:+-dict=$dict} -artifact_prefix="$work/" -print_final_stats=1 \
      "$work/corpus" "fuzz/corpus/$name" >>"$log" 2>&1 || status=finding
  fi
  seconds=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.0f", b - a }')
  count() { find "$work" -maxdepth 1 -name "$1-*" | wc -l; }
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$log" | tail -1)
  corpus=$(find "$work/corpus" -type f | wc -l)
  crashes=$(count crash) hangs=$(count timeout) leaks=$(count leak) ooms=$(count oom)
  if [ "$status" != ok ]; then
    failed=1
    echo "== $h: $status; the log: $log" >&2
    grep -m 3 -E "ERROR|runtime error|uncaught|terminate|deadly signal" "$log" >&2 || true
  fi
  rows+=("$(printf '| %s | %s | %s | %s | %s | %s | %s | %s MB | %s | %s |' "$h" "${execs:--}" \
    "$seconds" "$crashes" "$hangs" "$leaks" "$ooms" "${rss:--}" "$corpus" "$status")")
done
echo
echo "| harness | executions | seconds | crashes | hangs | leaks | out of memory | peak RSS | corpus | status |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
printf '%s\n' "${rows[@]}"
exit "$failed"
