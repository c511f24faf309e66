#!/usr/bin/env bash
# Tests sintonia-hosts in a scratch directory: what each discovery mode writes for each host, and
# that every bad inventory exits 2 with one line naming the file and line, writing nothing.
# (The files at work between real processes: tests/e2e/hosts/hosts_test.sh.) Exit status: 0 pass, 1 fail.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
gen=$here/sintonia-hosts
work=$(mktemp -d "${TMPDIR:-/tmp}/sintonia-hosts-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
failures=0
ok() { echo "ok   $*"; }
no() { echo "FAIL $*" >&2; failures=$((failures + 1)); }
has() {  # DESCRIPTION FILE TEXT: FILE contains TEXT
  if grep -qF -- "$3" "$2"; then ok "$1"; else no "$1: no '$3' in $2"; fi
}
lacks() {  # DESCRIPTION FILE TEXT
  if grep -qF -- "$3" "$2"; then no "$1: '$3' in $2"; else ok "$1"; fi
}
site() {  # DISCOVERY [GLOBAL LINES]: a ground station and two vehicles
  printf 'discovery = %s\ndomain = 150\n%s\n' "$1" "${2:-}"
  printf '[host gs]\nrole = ground\ninterface = eth0\naddress = 10.1.0.1\n'
  printf '[host v1]\nrole = vehicle\ninterface = wlan0\naddress = 10.1.0.11\nvendor = cyclone\n'
  printf '[host v2]   # a comment\nrole = vehicle\ninterface = wlan0\naddress = 10.1.0.12\ndaemons = sintonia-controller\n'
}
parses() { python3 -c 'import sys, xml.etree.ElementTree as E; [E.parse(f) for f in sys.argv[1:]]' "$@"; }

"$gen" --help >"$work/help" && grep -q "^usage: sintonia-hosts INVENTORY OUT" "$work/help" && ok "--help" || no "--help"

site multicast >"$work/m.conf"
"$gen" "$work/m.conf" "$work/m" >/dev/null
parses "$work"/m/*/*.xml && ok "multicast: every XML parses" || no "multicast: XML"
has "fast: the profile the backend loads" "$work/m/v1/fastdds.xml" '<participant profile_name="sintonia" is_default_profile="true">'
has "fast: whitelisted to the host's address" "$work/m/v1/fastdds.xml" '<interfaceWhiteList><address>10.1.0.11</address></interfaceWhiteList>'
has "fast: 4 MiB socket buffers" "$work/m/v1/fastdds.xml" '<receiveBufferSize>4194304</receiveBufferSize>'
lacks "fast multicast: no peers" "$work/m/v1/fastdds.xml" 'initialPeersList'
has "cyclone: the interface by name" "$work/m/v1/cyclonedds.xml" '<NetworkInterface name="wlan0" multicast="true"/>'
has "cyclone multicast: discovery only" "$work/m/v1/cyclonedds.xml" '<AllowMulticast>spdp</AllowMulticast>'
has "cyclone: 4 MiB socket buffers" "$work/m/v1/cyclonedds.xml" '<SocketReceiveBufferSize max="4194304B"/>'
has "env: the host's vendor and XML" "$work/m/v1/sintonia.env" 'SINTONIA_TRANSPORT="--vendor cyclone --domain 150 --partition sintonia --dds-config /etc/sintonia/cyclonedds.xml --security /etc/sintonia/security"'
has "env: the global vendor" "$work/m/gs/sintonia.env" '--vendor fast --domain 150 --partition sintonia --dds-config /etc/sintonia/fastdds.xml'
has "env: a vehicle's daemons" "$work/m/v1/sintonia.env" 'SINTONIA_DAEMONS="sintonia-plantsim sintonia-controller"'
has "env: the ground's daemons" "$work/m/gs/sintonia.env" 'SINTONIA_DAEMONS="sintonia-tuner sintonia-recorder"'
has "env: daemons as given" "$work/m/v2/sintonia.env" 'SINTONIA_DAEMONS="sintonia-controller"'
has "env: the rest of the shipped file" "$work/m/gs/sintonia.env" 'SINTONIA_FLEET=/etc/sintonia/fleet.conf'
[ "$(grep -c '^SINTONIA_TRANSPORT=' "$work/m/gs/sintonia.env")" = 1 ] && ok "env: one SINTONIA_TRANSPORT" || no "env: SINTONIA_TRANSPORT"

site unicast "security = insecure" >"$work/u.conf"
"$gen" "$work/u.conf" "$work/u" >/dev/null
parses "$work"/u/*/*.xml && ok "unicast: every XML parses" || no "unicast: XML"
for a in 10.1.0.1 10.1.0.11 10.1.0.12; do
  has "fast unicast: peer $a" "$work/u/v2/fastdds.xml" "<locator><udpv4><address>$a</address></udpv4></locator>"
  has "cyclone unicast: peer $a" "$work/u/v2/cyclonedds.xml" "<Peer address=\"$a\"/>"
done
has "fast unicast: own unicast locators only (no multicast)" "$work/u/v2/fastdds.xml" '<metatrafficUnicastLocatorList><locator><udpv4><address>10.1.0.12</address>'
has "cyclone unicast: no multicast" "$work/u/v2/cyclonedds.xml" '<AllowMulticast>false</AllowMulticast>'
has "env: insecure" "$work/u/v2/sintonia.env" '--dds-config /etc/sintonia/fastdds.xml --insecure"'

sed '/vendor = cyclone/d' "$work/m.conf" | sed 's/discovery = multicast/discovery = server\nserver_port = 12000/' >"$work/s.conf"
"$gen" "$work/s.conf" "$work/s" >/dev/null
parses "$work"/s/*/*.xml && ok "server: every XML parses" || no "server: XML"
has "server: clients name the ground station" "$work/s/v1/fastdds.xml" '<address>10.1.0.1</address><port>12000</port>'
has "server: the server's profile" "$work/s/gs/discovery-server.xml" '<discoveryProtocol>SERVER</discoveryProtocol>'
has "server: the ground runs it" "$work/s/gs/sintonia.env" 'SINTONIA_DISCOVERY_SERVER="-x /etc/sintonia/discovery-server.xml"'
[ ! -e "$work/s/v1/cyclonedds.xml" ] && [ ! -e "$work/s/v1/discovery-server.xml" ] && ok "server: no Cyclone file, server profile on the ground only" || no "server: extra files"

refuses() {  # DESCRIPTION LINE MESSAGE: the inventory on stdin exits 2 with "FILE:LINE: ...MESSAGE"
  local what=$1 line=$2 message=$3 rc=0
  cat >"$work/bad.conf"
  "$gen" "$work/bad.conf" "$work/bad" >/dev/null 2>"$work/err" || rc=$?
  if [ $rc = 2 ] && grep -qF "sintonia-hosts: $work/bad.conf${line:+:$line}: " "$work/err" && grep -qF -- "$message" "$work/err" &&
    [ "$(wc -l <"$work/err")" = 1 ] && [ ! -e "$work/bad" ]; then ok "refuses $what"
  else no "refuses $what: exit $rc, $(cat "$work/err")"; fi
}
refuses "a duplicate host" 11 "host 'gs' already defined on line 4" < <(site multicast | sed '11s/.*/[host gs]/')
refuses "a bad address" 16 "address '10.1.0.256': not an IPv4 address" < <(site multicast | sed 's/10.1.0.12/10.1.0.256/')
refuses "a multicast address" 16 "a host's unicast address" < <(site multicast | sed 's/10.1.0.12/224.0.0.1/')
refuses "a duplicate address" 16 "also host 'gs's" < <(site multicast | sed 's/10.1.0.12/10.1.0.1/')
refuses "an unknown key" 5 "unknown key 'rol'" < <(site multicast | sed 's/^role = ground/rol = ground/')
refuses "an unknown discovery" 1 "multicast, unicast or server" < <(site multicast | sed 's/^discovery = multicast/discovery = broadcast/')
refuses "a key given twice" 3 "'domain' given twice (first on line 2)" < <(site multicast "domain = 3")
refuses "a secured domain above 230" "" "secured domains are 0..230" < <(site multicast | sed 's/^domain = 150/domain = 231/')
refuses "a host without address" 8 "host 'v1' has no 'address'" < <(site multicast | sed '/^address = 10.1.0.11/d')
refuses "a bad interface name" 10 "interface 'wlan0;rm'" < <(site multicast | sed 's/^interface = wlan0/interface = wlan0;rm/')
refuses "a section that is not a host" 13 "a section is [host NAME]" < <(site multicast | sed 's/^\[host v2\].*/[vehicle v2]/')
refuses "Cyclone with a discovery server" 12 "Cyclone DDS cannot use a Fast DDS discovery server" < <(site server)
refuses "an unknown daemon" 17 "daemon 'sintonia-gains'" < <(site multicast | sed 's/^daemons = .*/daemons = sintonia-gains/')
refuses "more than 256 hosts" $((2 + 4 * 256)) "more than 256 hosts" < <(echo "domain = 1"; for i in $(seq 1 257); do
  printf '[host h%d]\nrole = vehicle\ninterface = eth0\naddress = 10.2.%d.%d\n' "$i" $((i / 200)) $((i % 200 + 1)); done)
rc=0; "$gen" "$work/missing.conf" "$work/x" 2>"$work/err" || rc=$?
[ $rc = 2 ] && grep -qF "$work/missing.conf: cannot read" "$work/err" && ok "refuses a missing file" || no "missing file: $rc"
rc=0; "$gen" 2>/dev/null || rc=$?
[ $rc = 2 ] && ok "usage: exit 2" || no "usage: exit $rc"

[ $failures = 0 ] && echo "sintonia_hosts_test.sh: all passed" || { echo "sintonia_hosts_test.sh: $failures failed" >&2; exit 1; }
