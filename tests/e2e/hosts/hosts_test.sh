#!/usr/bin/env bash
# Sintonia across hosts: a ground station gs and two vehicles v1, v2, each in its own network
# namespace, joined by a bridge, configured by deploy/hosts/sintonia-hosts from an inventory written
# here. Each host runs the daemons its generated sintonia.env names, by the ExecStart lines of the
# systemd units (deploy/systemd): v1 and v2 sintonia-plantsim (lockstep) and sintonia-controller for
# their quadcopter (quad-1, quad-2: the demo's detuned roll cascade), gs sintonia-tuner and
# sintonia-recorder; the demo's cascade job is sent from gs with `sintonia tune`. Each cascade must
# end PHASE_DONE with the gains the same job reaches on loopback (the four daemons in one namespace
# on the shipped loopback XMLs), within 1e-3 relative: what separates two loopback runs
# (tests/e2e/tuner/fleet_cascade_test.cc).
#
#   hosts_test.sh PLANTSIM CONTROLLER RECORDER TUNER SINTONIA [short|soak]
#
# short (default): Fast and Cyclone secured with multicast discovery, mixed (vehicles Cyclone,
# ground Fast, insecure) with unicast discovery, Fast through a discovery server (insecure), then
# one cascade per vendor with netem delay 50ms loss 5% on both ends of each vehicle's link (a kernel
# without netem: 5% loss each way by nftables, and the test says so). soak: 10 impaired cascades per
# vendor (5 runs tuning both vehicles at once, or 10 runs with one vehicle).
# Environment: SINTONIA_HOSTS_DOMAIN (default 150; the namespaces isolate the traffic anyway),
# SINTONIA_HOSTS_VEHICLES (default "v1 v2"), SINTONIA_HOSTS_RUNS (only the runs named),
# SINTONIA_HOSTS_KEEP=1 (keep the logs, in /tmp/sintonia-hosts-*).
# Exit status: 0 pass, 1 fail, 77 skipped (not root, no iproute2 or no network namespaces).
set -euo pipefail
repo=$(cd "$(dirname "$0")/../../.." && pwd)
[ $# -ge 5 ] || { echo "usage: hosts_test.sh PLANTSIM CONTROLLER RECORDER TUNER SINTONIA [short|soak]" >&2; exit 2; }
declare -A bin=([plantsim]=$1 [controller]=$2 [recorder]=$3 [tuner]=$4)
cli=$5 mode=${6:-short}
domain=${SINTONIA_HOSTS_DOMAIN:-150}
skip() { echo "hosts_test.sh: SKIPPED, $*"; exit 77; }
[ "$(id -u)" = 0 ] || skip "needs root for network namespaces"
command -v ip >/dev/null && command -v tc >/dev/null || skip "no ip and tc (iproute2)"
tag=sh$$
ip netns add "$tag-probe" 2>/dev/null || skip "ip netns is unavailable here"
ip netns del "$tag-probe"

work=$(mktemp -d /tmp/sintonia-hosts-XXXXXX)
read -r -a vehicles <<<"${SINTONIA_HOSTS_VEHICLES:-v1 v2}"
hosts=(gs "${vehicles[@]}")
declare -A addr=([gs]=10.77.0.1 [v1]=10.77.0.11 [v2]=10.77.0.12) asset=([v1]=quad-1 [v2]=quad-2)
assets=()
for v in "${vehicles[@]}"; do
  [ -n "${asset[$v]:-}" ] || { echo "SINTONIA_HOSTS_VEHICLES: v1 and/or v2" >&2; exit 2; }
  assets+=("${asset[$v]}")
done
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  for n in lo br "${hosts[@]}"; do ip netns del "$tag-$n" 2>/dev/null || true; done
  [ -n "${SINTONIA_HOSTS_KEEP:-}" ] || rm -rf "$work"
}
trap cleanup EXIT
failures=0
ok() { echo "ok   $*"; }
no() { echo "FAIL $*"; failures=$((failures + 1)); }

# The network: a bridge in a namespace of its own, a veth from each host's namespace to it.
ip netns add "$tag-br"
ip -n "$tag-br" link add br0 type bridge mcast_snooping 0
ip -n "$tag-br" link set br0 up
for h in "${hosts[@]}"; do
  ip netns add "$tag-$h"
  ip link add "veth-$h" netns "$tag-$h" type veth peer name "b-$h" netns "$tag-br"
  ip -n "$tag-br" link set "b-$h" master br0 up
  ip -n "$tag-$h" addr add "${addr[$h]}/24" dev "veth-$h"
  ip -n "$tag-$h" link set lo up
  ip -n "$tag-$h" link set "veth-$h" up
done
ip netns add "$tag-lo"
ip -n "$tag-lo" link set lo up

# The vehicles' links impaired: netem delay 50ms loss 5% on both ends of each link; on a kernel
# without netem (CONFIG_NET_SCH_NETEM), 5% loss each way only, by nftables in the vehicle's namespace.
if ip netns exec "$tag-lo" tc qdisc add dev lo root netem delay 1ms 2>/dev/null; then impairment=netem
elif command -v nft >/dev/null; then impairment=nft
else impairment=none; fi
ip netns exec "$tag-lo" tc qdisc del dev lo root 2>/dev/null || true
impair() {  # on|off
  local h
  for h in "${vehicles[@]}"; do
    case "$impairment-$1" in
      netem-on)
        ip netns exec "$tag-$h" tc qdisc replace dev "veth-$h" root netem delay 50ms loss 5%
        ip netns exec "$tag-br" tc qdisc replace dev "b-$h" root netem delay 50ms loss 5% ;;
      netem-off)
        ip netns exec "$tag-$h" tc qdisc del dev "veth-$h" root 2>/dev/null || true
        ip netns exec "$tag-br" tc qdisc del dev "b-$h" root 2>/dev/null || true ;;
      nft-on)
        ip netns exec "$tag-$h" nft -f - <<EOF
table inet impair {
  chain in { type filter hook input priority 0; iifname "veth-$h" numgen random mod 100 < 5 counter drop; }
  chain out { type filter hook output priority 0; oifname "veth-$h" numgen random mod 100 < 5 counter drop; }
}
EOF
        ;;
      nft-off) ip netns exec "$tag-$h" nft delete table inet impair 2>/dev/null || true ;;
    esac
  done
}
dropped() {  # packets the impairment dropped on the vehicles' links so far
  local h n=0 c
  for h in "${vehicles[@]}"; do
    if [ $impairment = netem ]; then
      c=$( { ip netns exec "$tag-$h" tc -s qdisc show dev "veth-$h"; ip netns exec "$tag-br" tc -s qdisc show dev "b-$h"; } |
        grep -o 'dropped [0-9]*' | awk '{s += $2} END {print s + 0}')
    else
      c=$(ip netns exec "$tag-$h" nft list table inet impair | grep -o 'packets [0-9]*' | awk '{s += $2} END {print s + 0}')
    fi
    n=$((n + c))
  done
  echo $n
}
case $impairment in
  netem) echo "impaired runs: netem delay 50ms loss 5% on both ends of each vehicle's link" ;;
  nft) echo "impaired runs: this kernel has no netem (CONFIG_NET_SCH_NETEM); 5% loss each way by nftables, no delay" ;;
  none) echo "impaired runs: SKIPPED, neither netem in the kernel nor nft (apt-get install nftables)" ;;
esac

"$repo/deploy/security/sintonia-pki" "$work/pki" add controller plantsim recorder tuner operator >/dev/null
fleet_of() { sed "s/quad-1/$1/g" "$repo/deploy/fleet/demo_tuning.conf"; }

# A unit's ExecStart as systemd expands it with the loaded environment: ${VAR} one word, $VAR
# split into words (as deploy/systemd/smoke.sh does); the daemon from bin[], the state under VAR_DIR.
unit_argv() {  # DAEMON VAR_DIR -> argv[]
  local line w v x
  line=$(sed -n 's/^ExecStart=//p' "$repo/deploy/systemd/sintonia-$1.service")
  line=${line//\/var\/lib\/sintonia/$2}
  argv=()
  for w in $line; do
    if [[ $w == /usr/local/bin/sintonia-$1 ]]; then argv+=("${bin[$1]}")
    elif [[ $w =~ ^\$\{([A-Z_]+)\}$ ]]; then argv+=("${!BASH_REMATCH[1]}")
    elif [[ $w =~ ^\$([A-Z_]+)$ ]]; then v=${!BASH_REMATCH[1]}; for x in $v; do argv+=("$x"); done
    else argv+=("$w"); fi
  done
}

# shellcheck disable=SC1090
load() { set -a; . "$run_dir/$1/etc/sintonia.env"; set +a; }  # HOST's environment file

start() {  # HOST NAME READY_PATTERN COMMAND...: in HOST's namespace; waits for READY_PATTERN
  local h=$1 name=$2 ready=$3
  shift 3
  local log=$run_dir/$h/$name
  ip netns exec "$tag-$h" "$@" >"$log.out" 2>"$log.err" &
  pids+=($!)
  running+=("$!:$h/$name")
  for _ in $(seq 1 600); do
    grep -Eq "$ready" "$log.out" && return 0
    kill -0 "${pids[-1]}" 2>/dev/null || break
    sleep 0.1
  done
  no "$run: $h/$name not ready ($ready)"
  tail -5 "$log.err"
  return 1
}

stop_all() {  # SIGTERM to every daemon of the run; each must exit 0
  local e pid rc
  for e in "${running[@]}"; do kill -TERM "${e%%:*}" 2>/dev/null || true; done
  for e in "${running[@]}"; do
    pid=${e%%:*} rc=0
    timeout 30 tail --pid="$pid" -f /dev/null || rc=timeout
    [ "$rc" = timeout ] || wait "$pid" || rc=$?
    [ "$rc" = 0 ] || no "$run: ${e#*:} exited $rc on SIGTERM"
  done
  running=()
}

cascade_args() {  # ASSET: the demo's cascade job (deploy/demo.sh)
  echo tune --asset "$1" --loop rate,angle,velocity --recipe quadcopter_cascade --reference quadcopter_rate \
    --param t_m_s=0.0136 --amplitude 0.2 --filter td_squared_normalized --policy guarded \
    --experiment-timeout-s 240 --job-timeout-s 900 --job-id "cascade-$1" --json
}

# The cascade on each ASSET from host HOST at once; each must end PHASE_DONE. Then each one's live
# gains, as JSON, into $run_dir/gains-ASSET.json.
tune() {  # HOST ASSET...
  local h=$1 a p
  shift
  local -A job=()
  load "$h"
  local started=$SECONDS
  for a in "$@"; do
    # shellcheck disable=SC2046,SC2086  # flag lists, split into words
    ip netns exec "$tag-$h" "$cli" $(cascade_args "$a") $SINTONIA_TRANSPORT >"$run_dir/$a.json" 2>"$run_dir/$a.err" &
    job[$a]=$!
    pids+=($!)
  done
  for a in "$@"; do
    p=0
    wait "${job[$a]}" || p=$?
    if [ $p = 0 ] && grep -q '"final_phase": *"PHASE_DONE"' "$run_dir/$a.json"; then
      ok "$run: $a cascade DONE within $((SECONDS - started)) s of its start"
    else no "$run: $a cascade exit $p: $(grep -o '"final_phase": *"[A-Z_]*"' "$run_dir/$a.json") $(tail -1 "$run_dir/$a.err")"; fi
  done
  for a in "$@"; do  # one asset at a time: `sintonia gains` stops 300 ms after the last state it got
    # shellcheck disable=SC2086
    ip netns exec "$tag-$h" "$cli" gains --asset "$a" --json --timeout 15 $SINTONIA_TRANSPORT >"$run_dir/gains-$a.json" || true
  done
}

# The four daemons and the cascade in one namespace on loopback, with the shipped XMLs: the gains
# every networked run must reach.
baseline() {
  run=loopback run_dir=$work/loopback running=()
  local etc=$run_dir/lo/etc
  mkdir -p "$etc" "$run_dir/lo/var"
  fleet_of quad-1 >"$etc/fleet.conf"
  sed -e "s#^SINTONIA_TRANSPORT=.*#SINTONIA_TRANSPORT=\"--vendor fast --domain $domain --dds-config $repo/deploy/fastdds_loopback.xml --insecure\"#" \
    -e "s#/etc/sintonia#$etc#g" "$repo/deploy/systemd/sintonia.env" >"$etc/sintonia.env"
  echo 'SINTONIA_PLANTSIM_ARGS="--clock lockstep --steps 100000000"' >>"$etc/sintonia.env"
  echo 'SINTONIA_TUNER_ARGS="--wait-gains-s 25"' >>"$etc/sintonia.env"
  load lo
  for d in controller recorder tuner plantsim; do
    unit_argv "$d" "$run_dir/lo/var"
    start lo "$d" "^READY|^sintonia-recorder: recording into" "${argv[@]}" || return 1
  done
  tune lo quad-1
  stop_all
  cp "$run_dir/gains-quad-1.json" "$work/baseline.json"
}

# One networked run: hosts configured by sintonia-hosts, their daemons started, the cascades sent.
# NAME DISCOVERY GROUND_VENDOR VEHICLE_VENDOR SECURITY(secured|insecure) NETEM(on|off) ASSET...
networked() {
  run=$1 run_dir=$work/$1 running=()
  local discovery=$2 gv=$3 vv=$4 security=$5 impaired=$6 h d
  shift 6
  mkdir -p "$run_dir"
  {
    echo "discovery = $discovery"
    echo "domain = $domain"
    echo "partition = hosts-$$"
    [ "$security" = secured ] || echo "security = insecure"
    for h in "${hosts[@]}"; do
      printf '[host %s]\nrole = %s\ninterface = veth-%s\naddress = %s\nvendor = %s\n' "$h" \
        "$([ $h = gs ] && echo ground || echo vehicle)" "$h" "${addr[$h]}" "$([ $h = gs ] && echo "$gv" || echo "$vv")"
    done
  } >"$run_dir/site.conf"
  "$repo/deploy/hosts/sintonia-hosts" "$run_dir/site.conf" "$run_dir/gen" >/dev/null || { no "$run: sintonia-hosts"; return 1; }
  # Each host's /etc/sintonia and /var/lib/sintonia, its own; lockstep plants.
  for h in "${hosts[@]}"; do
    local etc=$run_dir/$h/etc
    mkdir -p "$etc" "$run_dir/$h/var"
    cp "$run_dir/gen/$h/"* "$etc/"
    sed -i "s#/etc/sintonia#$etc#g" "$etc/sintonia.env"
    echo 'SINTONIA_PLANTSIM_ARGS="--clock lockstep --steps 100000000"' >>"$etc/sintonia.env"
    echo 'SINTONIA_TUNER_ARGS="--wait-gains-s 25"' >>"$etc/sintonia.env"
    if [ $h = gs ]; then for a in "${assets[@]}"; do fleet_of "$a"; done >"$etc/fleet.conf"; ids="tuner recorder operator"
    else fleet_of "${asset[$h]}" >"$etc/fleet.conf"; ids="controller plantsim"; fi
    # shellcheck disable=SC2086
    [ "$security" = insecure ] || "$repo/deploy/security/sintonia-pki" "$work/pki" bundle "$etc/security" $ids >/dev/null
  done
  impair "$impaired"
  if [ "$discovery" = server ]; then
    load gs
    # shellcheck disable=SC2086
    start gs discovery-server "Server is running" fast-discovery-server $SINTONIA_DISCOVERY_SERVER || return 1
    server=${running[-1]%%:*}
    unset 'running[-1]'  # not a Sintonia daemon: no exit status to check
  fi
  for d in controller recorder tuner plantsim; do
    for h in "${hosts[@]}"; do
      load "$h"
      [[ " $SINTONIA_DAEMONS " == *" sintonia-$d "* ]] || continue
      unit_argv "$d" "$run_dir/$h/var"
      local ready="^READY"
      [ $d = recorder ] && ready="^sintonia-recorder: recording into"
      n=$((3 * ${#vehicles[@]}))
      [ $d = tuner ] && ready="^READY tuner loops=$n gain_states=$n"  # every vehicle's loops seen from gs
      start "$h" "$d" "$ready" "${argv[@]}" || return 1
    done
  done
  tune gs "$@"
  if [ "$impaired" = on ]; then
    local lost
    lost=$(dropped)
    [ "$lost" -gt 0 ] && ok "$run: the impaired links dropped $lost packets" || no "$run: the impairment dropped nothing"
  fi
  stop_all
  [ "$discovery" != server ] || kill "$server"
  impair off
  compare "$@"
}

# Each ASSET's live gains (gains-ASSET.json of the run) against the loopback quad-1's, 1e-3 relative.
compare() {
  local out
  if out=$(python3 - "$work/baseline.json" "$run_dir" "$@" 2>&1 <<'EOF'
import json, sys
def gains(path, asset):
    try:
        loops = {l["loop_id"]: l["values"] for l in json.load(open(path))["loops"] if l["asset_id"] == asset}
    except (OSError, ValueError, KeyError) as e:
        sys.exit(f"{path}: no gains ({e})")
    missing = [n for n in ("rate", "angle", "velocity") if n not in loops]
    if missing:
        sys.exit(f"{path}: no gain state of {asset}/{','.join(missing)}")
    return [v for n in ("rate", "angle", "velocity") for v in loops[n]]
want = gains(sys.argv[1], "quad-1")
worst = 0.0
for asset in sys.argv[3:]:
    got = gains(f"{sys.argv[2]}/gains-{asset}.json", asset)
    worst = max([worst] + [abs(g - w) / abs(w) for g, w in zip(got, want)])
    print(asset, " ".join(f"{g:.6g}" for g in got))
print(f"worst relative difference to loopback {worst:.3g}")
sys.exit(0 if worst < 1e-3 else 1)
EOF
  ); then ok "$run: gains as on loopback: $(echo "$out" | tr '\n' ';')"
  else no "$run: gains not as on loopback: $(echo "$out" | tr '\n' ';')"; fi
}

t0=$SECONDS
baseline
ok "loopback baseline: $(python3 -c 'import json,sys; print(" ".join(f"{v:.6g}" for l in json.load(open(sys.argv[1]))["loops"] for v in l["values"]))' "$work/baseline.json")"
# NAME DISCOVERY GROUND_VENDOR VEHICLE_VENDOR SECURITY IMPAIRED ASSET...; $SINTONIA_HOSTS_RUNS
# (names, space-separated) runs only those.
maybe() {
  [ -z "${SINTONIA_HOSTS_RUNS:-}" ] || [[ " $SINTONIA_HOSTS_RUNS " == *" $1 "* ]] || return 0
  [ "$6" = off ] || [ $impairment != none ] || return 0
  networked "$@" && return 0
  local e  # a run that could not start its daemons: kill what it did start
  for e in "${running[@]}"; do kill -9 "${e%%:*}" 2>/dev/null || true; done
  running=()
  impair off
}
if [ "$mode" = soak ]; then
  [ $impairment != none ] || exit 77
  for i in $(seq 1 $((10 / ${#vehicles[@]}))); do  # 10 cascades per vendor
    maybe "fast-impaired-$i" multicast fast fast secured on "${assets[@]}"
    maybe "cyclone-impaired-$i" multicast cyclone cyclone secured on "${assets[@]}"
  done
else
  maybe fast multicast fast fast secured off "${assets[@]}"
  maybe cyclone multicast cyclone cyclone secured off "${assets[@]}"
  maybe mixed unicast fast cyclone insecure off "${assets[@]}"
  maybe fast-server server fast fast insecure off "${assets[@]}"
  maybe fast-impaired multicast fast fast secured on quad-1
  maybe cyclone-impaired multicast cyclone cyclone secured on quad-1
fi
echo "hosts_test.sh ($mode): $failures failures, $((SECONDS - t0)) s"
[ $failures = 0 ]
