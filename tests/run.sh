#!/usr/bin/env bash
# Sets up the machine, builds everything and runs every test (labels: unit, dds, e2e, soak).
# Pass ctest options to narrow it, e.g. `tests/run.sh -L unit`.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$root/build" -j"$(nproc)"
ctest --test-dir "$root/build" --output-on-failure -j"$(nproc)" "$@"
