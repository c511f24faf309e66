#!/usr/bin/env bash
# The Debian package: cpack builds it from BUILD; its control fields (name, version, the
# dependencies dpkg-shlibdeps found and the scripts' own), its maintainer scripts (make the user
# and /var/lib/sintonia, never enable or start a unit) and its files (/usr, units in
# /lib/systemd/system). It is not installed on this machine: it is extracted into WORK and the
# extracted host is checked as an installed one (host_checks.sh, prefix /usr).
#   deb_test.sh BUILD WORK VERSION        exit 0 pass, 1 fail, 77 skipped (no dpkg-deb/dpkg-shlibdeps)
set -euo pipefail
build=$1 work=$2 version=$3
here=$(cd "$(dirname "$0")" && pwd)
. "$here/host_checks.sh"
for tool in dpkg-deb dpkg-shlibdeps; do
  command -v $tool >/dev/null || { echo "deb_test.sh: SKIPPED, $tool not found (apt-get install dpkg-dev)" >&2; exit 77; }
done
failures=0
rm -rf "$work"
mkdir -p "$work"
start=$SECONDS
cpack --config "$build/CPackConfig.cmake" -B "$work" >"$work/cpack.log" 2>&1 || { cat "$work/cpack.log"; exit 1; }
debs=("$work"/sintonia_"$version"_*.deb)
deb=${debs[0]}
[ -f "$deb" ] || { echo "FAIL no sintonia_${version}_ARCH.deb in $work" >&2; cat "$work/cpack.log"; exit 1; }
echo "built $(basename "$deb") ($(du -h "$deb" | cut -f1)) in $((SECONDS - start)) s"

field() { dpkg-deb -f "$deb" "$1"; }
[ "$(field Package)" = sintonia ] && ok "Package: sintonia" || no "Package: $(field Package)"
[ "$(field Version)" = "$version" ] && ok "Version: $version" || no "Version: $(field Version)"
depends=$(field Depends)
echo "     Depends: $depends"
for p in openssl adduser plplot-driver-cairo libfastrtps2.9 libddsc0debian libprotobuf32 libc6; do
  [[ ", $depends," == *", $p"[\ ,]* ]] && ok "depends on $p" || no "Depends lacks $p"
done

dpkg-deb -I "$deb" >"$work/info"
dpkg-deb -e "$deb" "$work/control"
for s in postinst prerm postrm; do
  [ -x "$work/control/$s" ] && sh -n "$work/control/$s" && ok "maintainer script $s" || no "maintainer script $s missing or not sh"
done
grep -q 'adduser .*--system.* sintonia$' "$work/control/postinst" && ok "postinst makes the sintonia system user" ||
  no "postinst does not make the sintonia system user"
grep -q 'install -d -o sintonia -g sintonia -m 0750 /var/lib/sintonia' "$work/control/postinst" &&
  ok "postinst makes /var/lib/sintonia, sintonia's, 0750" || no "postinst does not make /var/lib/sintonia"
if grep -Eq 'systemctl[^#]*(enable|start|restart)|deb-systemd-(helper|invoke)' "$work/control"/post* "$work/control/prerm"; then
  no "a maintainer script enables or starts a unit"
else
  ok "no maintainer script enables or starts a unit"
fi

dpkg-deb -c "$deb" | awk '{print $6}' >"$work/files"
out=$(grep -Ev '^\./(usr/(bin|lib|include|share)/|lib/systemd/system/|$|usr/$|lib/$|lib/systemd/$)' "$work/files" || true)
[ -z "$out" ] && ok "every file under /usr or /lib/systemd/system" || no "files elsewhere: $out"
[ "$(grep -c '^\./lib/systemd/system/sintonia-.*\.service$' "$work/files")" = 4 ] && ok "the four units in /lib/systemd/system" ||
  no "not four units in /lib/systemd/system"

dpkg-deb -x "$deb" "$work/root"
check_host "$work/root/usr" "$work/root/lib/systemd/system" /usr "$version" "$build/bin" "$work"
[ $failures = 0 ] || { echo "$failures failures" >&2; exit 1; }
