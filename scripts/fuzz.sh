#!/usr/bin/env bash
# Runs every libFuzzer harness of a `make fuzz` build for a bounded time and fails on any
# finding (a crash, a sanitizer report, a broken contract, a leak, a timeout, an out-of-memory).
#   scripts/fuzz.sh [BUILD_DIR] [SECONDS_EACH] [NAMES]  (defaults: build-fuzz 20, every harness;
#                                                       NAMES: a regex, e.g. '.*_large')
# Corpus: BUILD_DIR/fuzz/seeds/<name> (make_seeds: product-written files and prefixes of the real
# files of ../shared/data; fuzz/make_source_seeds.py: recordings and pose files) +
# fuzz/regressions/<name> (every input a fuzzer found). New inputs the run discovers go to
# BUILD_DIR/fuzz/corpus/<name>; findings to BUILD_DIR/fuzz/findings/. Inputs may grow to 8 KiB or
# to the largest seed of the harness (bags), whichever is larger. The *_large harnesses (inputs:
# the parameters of a recording whose compressed chunk or message declares up to GBs honestly,
# fuzz/fuzz_large.hpp) run under 1 GB (-rss_limit_mb, -malloc_limit_mb; ASan's quarantine of freed
# memory cut to 16 MB, so RSS is the reader's) with a 30 s bound on one input; peak RSS in the line.
# A summary line per harness (executions, coverage, corpus size) goes to stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build-fuzz}
SECONDS_EACH=${2:-20}
NAMES=${3:-.*}
FUZZ=$BUILD/fuzz
SHARED=$(cd .. && pwd)/shared/data
rm -rf "$FUZZ/seeds"
"$FUZZ/make_seeds" "$FUZZ/seeds" "$SHARED" >/dev/null
/usr/bin/python3 fuzz/make_source_seeds.py "$FUZZ/seeds" >/dev/null
mkdir -p "$FUZZ/findings"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
if [ -x /usr/bin/llvm-symbolizer-14 ]; then  # reports with file:line (llvm-14; no unversioned link)
  export ASAN_SYMBOLIZER_PATH=${ASAN_SYMBOLIZER_PATH:-/usr/bin/llvm-symbolizer-14}
  export UBSAN_SYMBOLIZER_PATH=${UBSAN_SYMBOLIZER_PATH:-/usr/bin/llvm-symbolizer-14}
fi
failed=()
total=0
start=$SECONDS
for exe in "$FUZZ"/fuzz_*; do
  name=$(basename "$exe"); name=${name#fuzz_}
  [[ $name =~ ^($NAMES)$ ]] || continue
  corpus=$FUZZ/corpus/$name
  mkdir -p "$corpus"
  dirs=("$corpus" "$FUZZ/seeds/$name")
  [ -d "fuzz/regressions/$name" ] && dirs+=("fuzz/regressions/$name")
  log=$FUZZ/findings/$name.log
  max_len=$(find "$FUZZ/seeds/$name" -type f -printf '%s\n' | sort -n | tail -1)
  max_len=$(( ${max_len:-0} > 8192 ? max_len : 8192 ))
  limits=(-timeout=10 -rss_limit_mb=2048)
  asan=$ASAN_OPTIONS
  if [[ $name == *_large ]]; then
    limits=(-timeout=30 -rss_limit_mb=1024 -malloc_limit_mb=1024)
    max_len=256  # parameters, not a file
    asan=$ASAN_OPTIONS:quarantine_size_mb=16
  fi
  if ASAN_OPTIONS=$asan "$exe" -max_total_time="$SECONDS_EACH" "${limits[@]}" -max_len="$max_len" \
      -print_final_stats=1 -artifact_prefix="$FUZZ/findings/$name-" "${dirs[@]}" >"$log" 2>&1; then
    status=ok
  else
    status=FINDING
    failed+=("$name")
  fi
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  units=$(find "$corpus" -type f | wc -l)
  total=$((total + ${runs:-0}))
  rss=$(grep -o 'stat::peak_rss_mb: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  printf 'fuzz %-16s %-7s %9s executions in %ss, coverage %5s edges, corpus %s, peak RSS %s MB\n' "$name" "$status" \
    "${runs:-0}" "$SECONDS_EACH" "${cov:-0}" "$units" "${rss:-?}"
  if [ "$status" != ok ]; then
    first=$(grep -n -m1 -E 'runtime error|ERROR: |FUZZ FINDING' "$log" | cut -d: -f1 || true)
    tail -n +"${first:-1}" "$log" | head -60
    ls "$FUZZ/findings/$name-"* 2>/dev/null || true
  fi
done
echo "fuzz: $total executions in all, $((SECONDS - start)) s"
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in: ${failed[*]} (inputs in $FUZZ/findings/; add each to fuzz/regressions/<name>/ once fixed)"
  exit 1
fi
