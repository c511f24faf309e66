#!/usr/bin/env bash
# The main demo: sets up the machine, builds, and runs Sintonia live on loopback (Fast DDS):
# the demo fleet's plants and loops (a quadcopter roll cascade, a UPS inverter, a CSTR), the recorder,
# then the operator's view: the live gains of every loop and what the recorder holds. Stops cleanly.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build"
"$root/deploy/setup.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j"$(nproc)" --target sintonia-plantsim sintonia-controller sintonia-recorder \
  sintonia sintonia-gains sintonia-record

work=$(mktemp -d /tmp/sintonia-demo-XXXXXX)
domain=$(( 1 + $$ % 90 ))
flags=(--vendor fast --domain "$domain" --partition "demo-$$")
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap cleanup EXIT

start() {  # name, ready pattern, command...
  local name=$1 ready=$2; shift 2
  "$@" > "$work/$name.out" 2> "$work/$name.err" &
  pids+=($!)
  for _ in $(seq 1 200); do
    grep -Eq "$ready" "$work/$name.out" 2>/dev/null && { echo "started $name"; return; }
    kill -0 "${pids[-1]}" 2>/dev/null || break
    sleep 0.1
  done
  echo "demo: $name did not start:"; cat "$work/$name.err"; exit 1
}

fleet="$root/deploy/fleet/fleet.conf"
start recorder "recording into" "$build/services/recorder/daemon/sintonia-recorder" --output "$work/recordings" "${flags[@]}"
start controller "^READY" "$build/services/controller/node/sintonia-controller" --config "$fleet" --state-dir "$work/gains" --clock realtime "${flags[@]}"
start plantsim "^READY" "$build/services/plantsim/node/sintonia-plantsim" --config "$fleet" --clock realtime "${flags[@]}"

echo; echo "== live gains of every loop (sintonia gains)"
"$build/bin/sintonia" gains --history "${flags[@]}" --timeout 15
echo; echo "== the loops run for 5 s in real time"
sleep 5
cleanup; pids=()
echo; echo "== what the recorder holds (sintonia record info), quadcopter rate loop"
"$build/bin/sintonia" record info "$work"/recordings/quad-1/rate/*.mcap | head -30
echo; echo "demo: recordings and gains are in $work"
