#!/usr/bin/env bash
# Checks every unit here with `systemd-analyze verify` and `systemd-analyze security` (exposure at
# most 4.0, "OK"), neither of which needs a running systemd.
#   deploy/systemd/verify.sh [BIN_DIR]             the units here
#   deploy/systemd/verify.sh --installed UNIT_DIR  the units an install wrote (PREFIX/lib/systemd/system)
# The units here name /usr/local/bin/<daemon>; verify needs those files to exist, so the check runs
# on copies whose ExecStart points into BIN_DIR (e.g. an install tree: DESTDIR/usr/local/bin).
# Without BIN_DIR, empty stand-in executables are used (the unit syntax, directives and paths are
# still checked). Installed units are checked as they are: their ExecStart names the installed
# daemons. Exit status: 0 when every unit verifies, 1 otherwise.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
command -v systemd-analyze >/dev/null || { echo "verify.sh: SKIPPED, systemd-analyze not found (apt-get install systemd)" >&2; exit 77; }
work=$(mktemp -d /tmp/sintonia-units-XXXXXX)
trap 'rm -rf "$work"' EXIT
if [ "${1:-}" = --installed ]; then
  units=("${2:?usage: verify.sh --installed UNIT_DIR}"/sintonia-*.service)
  [ -e "${units[0]}" ] || { echo "verify.sh: no sintonia-*.service in $2" >&2; exit 1; }
  bin=/usr/local/bin  # nothing to replace
else
  units=("$here"/*.service)
  bin=${1:-}
  if [ -z "$bin" ]; then
    bin=$work/bin
    mkdir -p "$bin"
    for d in sintonia-plantsim sintonia-controller sintonia-recorder sintonia-tuner; do
      printf '#!/bin/sh\n' > "$bin/$d"
      chmod +x "$bin/$d"
    done
  fi
  bin=$(cd "$bin" && pwd)
fi
mkdir -p "$work/units"
status=0
for unit in "${units[@]}"; do
  name=$(basename "$unit")
  sed "s#/usr/local/bin/#$bin/#" "$unit" > "$work/units/$name"
  if out=$(systemd-analyze verify "$work/units/$name" 2>&1) && [ -z "$out" ]; then
    echo "ok   $name"
  else
    echo "FAIL $name"
    echo "$out" | sed "s#$work/units/##g; s#$bin/#/usr/local/bin/#g"
    status=1
  fi
  exposure=$(systemd-analyze security --offline=true --threshold=40 "$work/units/$name" 2>&1 | tail -1) || {
    echo "FAIL $name: $exposure (the threshold is 4.0)"
    status=1
    continue
  }
  echo "     $exposure"
done
exit $status
