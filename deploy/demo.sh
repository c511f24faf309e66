#!/usr/bin/env bash
# The main demo: sets up the machine, builds, and runs Sintonia live on loopback.
# Today: a talker on Fast DDS and a listener on Cyclone DDS exchange typed loop samples.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/deploy/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$root/build" --target sintonia-demo -j"$(nproc)"
demo="$root/build/services/common/transport/sintonia-demo"
domain=$(( 1 + $$ % 90 ))
"$demo" listener --vendor cyclone --domain "$domain" --partition "demo-$$" &
listener=$!
trap 'kill $listener 2>/dev/null || true' EXIT
"$demo" talker --vendor fast --domain "$domain" --partition "demo-$$"
wait $listener
