#!/usr/bin/env bash
# DDS Security's cost, secured against unsecured in the same run (BENCHMARKS.md, "DDS Security"):
# round trip and throughput (bench_transport), lockstep steps/s (bench_loops), recorder ingest
# (bench_recorder_dds), and the discovery time of a 4-daemon fleet: from starting recorder,
# controller, tuner and plantsim at once to the tuner's READY with every loop's GainState.
#   deploy/security/bench_security.sh [BUILD_DIR]      (default build/)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$root/build}" && pwd)
work=$(mktemp -d /tmp/sintonia-bench-security-XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
"$root/deploy/security/sintonia-pki" "$work/pki" add recorder controller tuner plantsim operator bench bench-peer >/dev/null

echo "== discovery: 4 daemons started at once until the tuner is READY with every GainState (demo fleet)"
fleet="$root/deploy/fleet/demo_tuning.conf"
for vendor in fast cyclone; do
  for security in off on; do
    times=()
    for run in 1 2 3; do
      flags=(--vendor "$vendor" --domain 229 --partition "disc-$$-$run")
      if [ $security = on ]; then flags+=(--security "$work/pki"); else flags+=(--insecure); fi
      rm -rf "$work/run" && mkdir -p "$work/run"
      start=$(date +%s.%N)
      "$build/services/recorder/daemon/sintonia-recorder" --output "$work/run/rec" "${flags[@]}" >/dev/null 2>&1 & pids+=($!)
      "$build/services/controller/daemon/sintonia-controller" --config "$fleet" "${flags[@]}" >/dev/null 2>&1 & pids+=($!)
      "$build/services/tuner/daemon/sintonia-tuner" --config "$fleet" --state-dir "$work/run/t" --wait-gains-s 30 \
        "${flags[@]}" > "$work/run/tuner.out" 2>/dev/null & pids+=($!)
      "$build/services/plantsim/daemon/sintonia-plantsim" --config "$fleet" --steps 100000000 "${flags[@]}" >/dev/null 2>&1 & pids+=($!)
      for _ in $(seq 1 600); do grep -q "^READY tuner loops=3 gain_states=3" "$work/run/tuner.out" && break; sleep 0.05; done
      ready=$(date +%s.%N)
      grep -q "^READY tuner loops=3 gain_states=3" "$work/run/tuner.out" || echo "   ($vendor $security run $run: not ready in 30 s)"
      times+=("$(awk -v a="$start" -v b="$ready" 'BEGIN { printf "%.2f", b - a }')")
      for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
      for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
      pids=()
    done
    echo "$vendor security $security: ${times[*]} s"
  done
done

echo; echo "== round trip and throughput"
"$build/services/common/transport/bench_transport" --pings 2000 --seconds 2 --security "$work/pki"
echo; echo "== lockstep loop"
"$build/tests/e2e/loops/bench_loops" --steps 50000 --pings 2000 --pairs fast/fast,cyclone/cyclone,fast/cyclone,cyclone/fast \
  --security "$work/pki"
for vendor in fast cyclone; do
  echo; echo "== recorder ingest ($vendor)"
  "$build/services/recorder/daemon/bench_recorder_dds" --seconds 5 --vendor "$vendor" --security "$work/pki"
done
