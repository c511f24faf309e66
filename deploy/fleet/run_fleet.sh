#!/bin/sh
# Starts the demo fleet: one controller and one plantsim for deploy/fleet/fleet.conf.
#   deploy/fleet/run_fleet.sh [build-dir] [vendor] [domain] [clock]
# Ctrl-C (or SIGTERM) stops both. Gains persist under ${SINTONIA_STATE_DIR:-/tmp/sintonia-fleet-gains}.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
build=${1:-$here/../../build}
vendor=${2:-cyclone}
domain=${3:-7}
clock=${4:-lockstep}
state=${SINTONIA_STATE_DIR:-/tmp/sintonia-fleet-gains}
common="--config $here/fleet.conf --vendor $vendor --domain $domain --clock $clock"
"$build/services/controller/daemon/sintonia-controller" $common --state-dir "$state" &
ctrl=$!
"$build/services/plantsim/daemon/sintonia-plantsim" $common &
plant=$!
trap 'kill -TERM $plant $ctrl 2>/dev/null; wait $plant $ctrl' INT TERM
wait $plant $ctrl
