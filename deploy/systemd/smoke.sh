#!/usr/bin/env bash
# Runs each unit's ExecStart line as systemd would expand it (EnvironmentFile from sintonia.env,
# $VAR split into words, ${VAR} one word), without systemd: /var/lib/sintonia and /etc/sintonia
# are mapped into a temporary directory, the binaries come from BIN_DIR. Each daemon must print
# READY (the recorder: "recording into DIR"), then stop on SIGTERM with exit 0 within the unit's TimeoutStopSec.
#   deploy/systemd/smoke.sh BIN_DIR [DOMAIN]      (e.g. DESTDIR/usr/local/bin; domain default 230)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
bin=$(cd "${1:?usage: smoke.sh BIN_DIR [DOMAIN]}" && pwd)
domain=${2:-230}
work=$(mktemp -d /tmp/sintonia-smoke-XXXXXX)
pids=()
cleanup() { for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done; rm -rf "$work"; }
trap cleanup EXIT
mkdir -p "$work/etc" "$work/var"
cp "$repo/deploy/fleet/fleet.conf" "$work/etc/fleet.conf"
cp "$repo/deploy/cyclonedds_loopback.xml" "$work/etc/cyclonedds.xml"
"$repo/deploy/security/sintonia-pki" "$work/etc/security" add controller recorder tuner plantsim operator >/dev/null
# The shipped environment file, on a private domain and partition.
sed -e "s#/etc/sintonia#$work/etc#g" -e "s#--domain [0-9]*#--domain $domain#" \
    -e "s#--partition [^ \"]*#--partition smoke-$$#" "$here/sintonia.env" > "$work/etc/sintonia.env"
set -a; . "$work/etc/sintonia.env"; set +a
status=0
for unit in sintonia-controller sintonia-recorder sintonia-tuner sintonia-plantsim; do
  file="$here/$unit.service"
  line=$(sed -n 's/^ExecStart=//p' "$file")
  stop_s=$(sed -n 's/^TimeoutStopSec=//p' "$file")
  for d in $(sed -n 's/^StateDirectory=//p' "$file"); do mkdir -p "$work/var/$d"; done
  line=${line//\/usr\/local\/bin\//$bin/}
  line=${line//\/var\/lib\/sintonia/$work/var/sintonia}
  # ${VAR}: one word; $VAR: split into words (bash word splitting of the unquoted expansion).
  words=()
  for w in $line; do
    if [[ $w =~ ^\$\{([A-Z_]+)\}$ ]]; then words+=("${!BASH_REMATCH[1]}")
    elif [[ $w =~ ^\$([A-Z_]+)$ ]]; then v=${!BASH_REMATCH[1]}; for x in $v; do words+=("$x"); done
    else words+=("$w"); fi
  done
  "${words[@]}" > "$work/$unit.out" 2> "$work/$unit.err" &
  pid=$!
  pids+=("$pid")
  ready=0
  for _ in $(seq 1 300); do
    if grep -Eq "^READY|^sintonia-recorder: recording into" "$work/$unit.out" 2>/dev/null; then ready=1; break; fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  if [ $ready = 1 ]; then echo "ready $unit"; else echo "FAIL  $unit: no READY"; cat "$work/$unit.err"; status=1; fi
done
# The operator's view of the running fleet, through the installed front end.
if gains=$("$bin/sintonia" gains $SINTONIA_TRANSPORT --timeout 15 2>&1); then
  echo "ok    sintonia gains: $(echo "$gains" | wc -l) loops live"
  echo "$gains" | sed 's/^/      /'
else
  echo "FAIL  sintonia gains: $gains"; status=1
fi
for i in "${!pids[@]}"; do
  pid=${pids[$i]}
  kill -TERM "$pid" 2>/dev/null || true
done
units=(sintonia-controller sintonia-recorder sintonia-tuner sintonia-plantsim)
for i in "${!pids[@]}"; do
  pid=${pids[$i]}; unit=${units[$i]}
  stop_s=$(sed -n 's/^TimeoutStopSec=//p' "$here/$unit.service")
  rc=0
  if timeout "$stop_s" tail --pid="$pid" -f /dev/null; then wait "$pid" || rc=$?; else rc=timeout; fi
  if [ "$rc" = 0 ]; then echo "ok    $unit: SIGTERM -> exit 0"; else echo "FAIL  $unit: SIGTERM -> $rc"; tail -3 "$work/$unit.err"; status=1; fi
done
exit $status
