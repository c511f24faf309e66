#!/usr/bin/env bash
# A project outside Sintonia (consumer/) builds against the installed VRFT library and designs the
# PI it should: with find_package(Sintonia) (MODE cmake) or with pkg-config sintonia (MODE pkgconfig).
#   consumer_test.sh cmake|pkgconfig PREFIX WORK      exit 0 pass, 1 fail, 77 skipped (no pkg-config)
set -euo pipefail
mode=$1 prefix=$2 work=$3
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work"
mkdir -p "$work"
case "$mode" in
cmake)
  cmake -S "$here/consumer" -B "$work" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 ||
    { cat "$work/configure.log"; exit 1; }
  # The installed package, not some other one on the machine.
  grep -qx "Sintonia_DIR:PATH=$prefix/lib/cmake/Sintonia" "$work/CMakeCache.txt" ||
    { echo "FAIL found $(grep ^Sintonia_DIR "$work/CMakeCache.txt"), not $prefix's" >&2; exit 1; }
  cmake --build "$work" >"$work/build.log" 2>&1 || { cat "$work/build.log"; exit 1; }
  ;;
pkgconfig)
  command -v pkg-config >/dev/null || { echo "consumer_test.sh: SKIPPED, pkg-config not found (apt-get install pkg-config)" >&2; exit 77; }
  flags=$(PKG_CONFIG_PATH=$prefix/lib/pkgconfig pkg-config --cflags --libs sintonia)
  echo "pkg-config --cflags --libs sintonia: $flags"
  # shellcheck disable=SC2086  # the flags are words
  c++ -std=c++20 -O2 -o "$work/consumer" "$here/consumer/main.cc" $flags
  ;;
*) echo "usage: consumer_test.sh cmake|pkgconfig PREFIX WORK" >&2; exit 2 ;;
esac
out=$("$work/consumer")
echo "consumer: $out"
[ "$out" = "rho 0.720000 varrho 0.080000" ] || { echo "FAIL expected rho 0.720000 varrho 0.080000" >&2; exit 1; }
