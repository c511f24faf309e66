#!/usr/bin/env bash
# Installs every Debian package Sintonia needs to build, test and run, and the npm test tools.
# Idempotent: a second run installs nothing new. Needs root (or sudo).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)

packages=(
  build-essential cmake ninja-build pkg-config git cpp
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless fastdds-tools
  cyclonedds-dev cyclonedds-tools
  libeigen3-dev libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev
  libzstd-dev liblz4-dev zlib1g-dev nlohmann-json3-dev libcli11-dev
  libplplot-dev plplot-driver-cairo
  openssl libssl-dev  # DDS Security: the PKI script (deploy/security) and the checks of its files
  clang libclang-rt-14-dev  # the fuzz harnesses (tests/fuzz): libFuzzer, ASan, UBSan
  python3
  iproute2 nftables  # the multi-host test (tests/e2e/hosts): namespaces, netem, or nftables loss without netem
  dpkg-dev  # the Debian package (cpack): dpkg-shlibdeps finds its dependencies
)
# npm may come from outside Debian (a newer Node); only ask Debian for it when it is missing.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -q
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present"
fi

# The independent MCAP reader used by the recorder tests.
if [ -f "$here/tests/mcap/package.json" ] && [ ! -d "$here/tests/mcap/node_modules/@mcap/core" ]; then
  echo "setup: installing npm test tools"
  (cd "$here/tests/mcap" && npm install --no-audit --no-fund --silent)
fi
