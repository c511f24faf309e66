#!/usr/bin/env bash
# `cmake --install BUILD --prefix PREFIX` gives a complete host: every file in its place, the units
# naming PREFIX, and the installed programs run (host_checks.sh). PREFIX is emptied first; the
# consumer tests and the units' check use it afterwards (ctest fixture sintonia_prefix).
#   install_test.sh BUILD PREFIX VERSION        exit 0 pass, 1 fail
set -euo pipefail
build=$1 prefix=$2 version=$3
here=$(cd "$(dirname "$0")" && pwd)
. "$here/host_checks.sh"
failures=0
rm -rf "$prefix"
work=$(mktemp -d "${TMPDIR:-/tmp}/sintonia-install-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
start=$SECONDS
cmake --install "$build" --prefix "$prefix" --strip >"$work/install.log" 2>&1 || { cat "$work/install.log"; exit 1; }
echo "installed in $((SECONDS - start)) s"
check_host "$prefix" "$prefix/lib/systemd/system" "$prefix" "$version" "$build/bin" "$work"
[ $failures = 0 ] || { echo "$failures failures" >&2; exit 1; }
