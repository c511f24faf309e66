#!/usr/bin/env bash
# Sets up the machine, builds everything and runs every test but the long soak runs (labels: unit,
# dds, e2e; each soak test has a short version among them), then each fuzz harness for 5 s
# (tests/fuzz/run.sh). Pass ctest options to choose instead, e.g. `tests/run.sh -L unit`, or
# `tests/run.sh -L soak` for the soak runs; the fuzzers then do not run.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$root/build" -j"$(nproc)"
if [ $# -gt 0 ]; then
  exec ctest --test-dir "$root/build" --output-on-failure -j"$(nproc)" "$@"
fi
rc=0
ctest --test-dir "$root/build" --output-on-failure -j"$(nproc)" -LE soak || rc=$?
bash "$root/tests/fuzz/run.sh" 5 || rc=1
exit $rc
