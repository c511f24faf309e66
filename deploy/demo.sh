#!/usr/bin/env bash
# The main demo: sets up the machine, builds, and runs Sintonia on loopback (Fast DDS, with DDS Security):
#   0. makes a PKI: CAs, governance and an identity with its permissions for each daemon and the CLI
#   1. starts the four daemons (recorder, controller, tuner, plantsim) for a quadcopter on detuned gains
#   2. tunes its roll cascade end to end with the thesis's recipe (rate and angle by flexible VRFT,
#      a validation trial, velocity PI by VRFT), each step verified and committed through a guarded trial
#   3. prints the result, the live gains and the report's path
#   4. stops everything cleanly (SIGTERM)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build"
"$root/deploy/setup.sh"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j"$(nproc)" --target sintonia-plantsim sintonia-controller sintonia-recorder \
  sintonia-tuner sintonia sintonia-tune sintonia-gains sintonia-record

work=$(mktemp -d /tmp/sintonia-demo-XXXXXX)
domain=$(( 1 + $$ % 90 ))
# Secured: a PKI of its own (deploy/security), one identity per daemon and the operator's for the CLI.
"$root/deploy/security/sintonia-pki" "$work/security" add recorder controller tuner plantsim operator >/dev/null
flags=(--vendor fast --domain "$domain" --partition "demo-$$" --security "$work/security")
fleet="$root/deploy/fleet/demo_tuning.conf"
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
  for _ in $(seq 1 400); do
    grep -Eq "$ready" "$work/$name.out" 2>/dev/null && { echo "started $name"; return; }
    kill -0 "${pids[-1]}" 2>/dev/null || break
    sleep 0.1
  done
  echo "demo: $name did not start:"; cat "$work/$name.err"; exit 1
}

start recorder "recording into" "$build/services/recorder/daemon/sintonia-recorder" --output "$work/recordings" "${flags[@]}"
start controller "^READY" "$build/services/controller/daemon/sintonia-controller" --config "$fleet" --state-dir "$work/gains" "${flags[@]}"
start tuner "^READY tuner" "$build/services/tuner/daemon/sintonia-tuner" --config "$fleet" --state-dir "$work/tuner" --report-dir "$work/reports" --wait-gains-s 25 "${flags[@]}"
start plantsim "^READY" "$build/services/plantsim/daemon/sintonia-plantsim" --config "$fleet" --steps 100000000 "${flags[@]}"

echo; echo "== gains before the job"
"$build/bin/sintonia" gains "${flags[@]}" --timeout 15
echo; echo "== sintonia tune: the quadcopter roll cascade (thesis recipe, guarded trials)"
"$build/bin/sintonia" tune --asset quad-1 --loop rate,angle,velocity --recipe quadcopter_cascade \
  --reference quadcopter_rate --param t_m_s=0.0136 --amplitude 0.2 --filter td_squared_normalized --policy guarded \
  --experiment-timeout-s 240 --job-timeout-s 900 --job-id demo-cascade "${flags[@]}"
echo; echo "== gains after the job"
"$build/bin/sintonia" gains --history "${flags[@]}" --timeout 15
echo; echo "== report: $work/reports/demo-cascade"
cat "$work/reports/demo-cascade/report.md" 2>/dev/null || ls "$work/reports/demo-cascade"
ls "$work/reports/demo-cascade"
cleanup; pids=()
echo; echo "demo: stopped; recordings, gains and the report are in $work"
