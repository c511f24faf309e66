#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang, AddressSanitizer + UBSan, without DDS) in build-fuzz/
# and runs each for SECONDS (default 5): tests/run.sh runs the short version; a longer run is
#   bash tests/fuzz/run.sh 600
# Seeds: the committed text inputs (design specs, fleet files, CSV data) and the binary formats'
# inputs that fuzz_seeds writes with the project's own writers. New corpus entries stay in
# build-fuzz/corpus/<harness>/; a crash leaves its input in build-fuzz/crashes/ and fails the run.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
secs=${1:-5}
if ! command -v clang++ >/dev/null 2>&1; then
  echo "fuzz: SKIPPED, clang++ is not installed (deploy/setup.sh installs it)"
  exit 0
fi
build=$root/build-fuzz
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DSINTONIA_WITH_DDS=OFF -DSINTONIA_FUZZ=ON "${launcher[@]}" >/dev/null
cmake --build "$build" --target sintonia_fuzzers -j"$(nproc)"
bin=$build/tests/fuzz
seeds=$build/seeds
rm -rf "$seeds"
"$bin/fuzz_seeds" "$seeds"
mkdir -p "$build/crashes"

declare -A text_seeds=(
  [fuzz_design_spec]=$root/services/tuner/examples
  [fuzz_fleet_file]=$root/deploy/fleet
  [fuzz_csv]=$root/tests/data/vrft
)
failed=0
printf '%-18s %12s %10s %8s\n' harness executions exec/s corpus
for h in fuzz_mcap fuzz_journal fuzz_gain_store fuzz_fleet_file fuzz_design_spec fuzz_csv fuzz_campaign_journal fuzz_dataset_chunks \
    fuzz_requests; do
  corpus=$build/corpus/$h
  mkdir -p "$corpus"
  dirs=("$corpus")
  [ -d "$seeds/$h" ] && dirs+=("$seeds/$h")
  [ -n "${text_seeds[$h]:-}" ] && dirs+=("${text_seeds[$h]}")
  log=$build/$h.log
  if ! "$bin/$h" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="$build/crashes/$h-" "${dirs[@]}" >"$log" 2>&1; then
    echo "fuzz: $h FAILED (input in $build/crashes/):"
    grep -A30 -E "ERROR|runtime error|deadly signal|Test unit written" "$log" | head -60
    failed=1
    continue
  fi
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  printf '%-18s %12s %10s %8s\n' "$h" "$runs" "$rate" "$(ls "$corpus" | wc -l)"
done
exit $failed
