#!/usr/bin/env bash
# Sets up the machine, builds everything and runs every test but the long soak runs (labels: unit,
# dds, e2e; each soak test has a short version among them). Pass ctest options to choose, e.g.
# `tests/run.sh -L unit`, or `tests/run.sh -L soak` for the soak runs.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$root/build" -j"$(nproc)"
if [ $# -eq 0 ]; then set -- -LE soak; fi
ctest --test-dir "$root/build" --output-on-failure -j"$(nproc)" "$@"
