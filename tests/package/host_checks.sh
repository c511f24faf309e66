# Sourced by install_test.sh and deb_test.sh: check_host, the one list of what an installed host
# holds and the programs that must run from it. Counts failures in $failures (set by the caller).
#   check_host ROOT UNIT_DIR PREFIX VERSION COMMAND_DIR WORK
# ROOT is where the prefix's files are now (P for an install, EXTRACTED/usr for the package),
# UNIT_DIR where the units are, PREFIX the prefix the files name (the units' ExecStart=),
# COMMAND_DIR the build's bin/ (every user command built there must be installed), WORK scratch.
ok() { echo "ok   $*"; }
no() { echo "FAIL $*" >&2; failures=$((failures + 1)); }
expect_file() { if [ -f "$1" ]; then ok "$1"; else no "$1 missing"; fi; }

check_host() {
  local root=$1 unit_dir=$2 prefix=$3 version=$4 command_dir=$5 work=$6 f d out
  for f in "$command_dir"/*; do expect_file "$root/bin/$(basename "$f")"; done
  for f in sintonia sintonia-tuner sintonia-plantsim sintonia-controller sintonia-recorder sintonia-pki sintonia-hosts \
           sintonia-design sintonia-gains sintonia-tune sintonia-record; do
    [ -x "$root/bin/$f" ] || no "$root/bin/$f not executable"
  done
  for f in share/sintonia/security/roles.conf \
           share/sintonia/examples/sintonia.env share/sintonia/examples/fleet.conf \
           share/sintonia/examples/fastdds_loopback.xml share/sintonia/examples/cyclonedds_loopback.xml \
           share/doc/sintonia/LICENSE share/doc/sintonia/README.md share/doc/sintonia/BENCHMARKS.md \
           share/doc/sintonia/docs/methods.md share/doc/sintonia/systemd/README.md \
           share/doc/sintonia/security/README.md share/doc/sintonia/fleet/README.md \
           lib/libsintonia_vrft.a lib/libsintonia_control.a lib/libsintonia_signal.a \
           include/sintonia/vrft/design.h include/sintonia/control/controller.h \
           include/sintonia/signal/transfer_function.h \
           lib/cmake/Sintonia/SintoniaConfig.cmake lib/cmake/Sintonia/SintoniaConfigVersion.cmake \
           lib/cmake/Sintonia/SintoniaTargets.cmake lib/pkgconfig/sintonia.pc; do
    expect_file "$root/$f"
  done
  # Only the pure design core's headers: nothing of the transport, the daemons or the simulation.
  out=$(find "$root/include" -type f -printf '%P\n' | grep -Ev '^sintonia/(signal|control|vrft)/[a-z_]+\.h$' || true)
  if [ -d "$root/include" ] && [ -z "$out" ]; then ok "include/ holds only sintonia/{signal,control,vrft}"
  else no "include/ missing or also holding: $out"; fi

  for d in plantsim controller recorder tuner; do
    f=$unit_dir/sintonia-$d.service
    expect_file "$f"
    [ -f "$f" ] || continue
    grep -q "^ExecStart=$prefix/bin/sintonia-$d " "$f" && ok "  ExecStart=$prefix/bin/sintonia-$d" ||
      no "$f: ExecStart does not name $prefix/bin/sintonia-$d: $(grep ^ExecStart= "$f")"
    grep -q "^Documentation=file://$prefix/share/doc/sintonia/systemd/README.md$" "$f" ||
      no "$f: Documentation= does not name $prefix/share/doc/sintonia/systemd/README.md"
    ! grep -q /usr/local/ "$f" || [ "$prefix" = /usr/local ] || no "$f still names /usr/local/"
  done

  out=$("$root/bin/sintonia" --version 2>&1) && [ "$out" = "sintonia $version" ] &&
    ok "sintonia --version: $out" || no "sintonia --version: '$out'"
  # The front end runs sintonia-X from its own (installed) directory.
  out=$("$root/bin/sintonia" design --help 2>&1) && [[ $out == *"usage: sintonia design"* ]] &&
    ok "sintonia design --help runs the installed sintonia-design" || no "sintonia design --help: $out"
  for d in tuner plantsim controller recorder; do
    out=$("$root/bin/sintonia-$d" --version 2>&1) && [[ $out == *"$version"* ]] &&
      ok "sintonia-$d --version: $out" || no "sintonia-$d --version: '$out'"
  done
  out=$("$root/bin/sintonia-pki" --help 2>&1) && [[ $out == *"$root/share/sintonia/security/roles.conf"* ]] &&
    ok "sintonia-pki --help names the installed roles file" || no "sintonia-pki --help: $out"
  printf 'discovery = multicast\n\n[host gs]\nrole = ground\ninterface = eth0\naddress = 10.1.0.1\n' >"$work/inventory.conf"
  out=$("$root/bin/sintonia-hosts" "$work/inventory.conf" "$work/site" 2>&1) && [ -f "$work/site/gs/sintonia.env" ] &&
    ok "the installed sintonia-hosts writes a host's files from the installed environment" || no "sintonia-hosts: $out"
  if command -v openssl >/dev/null; then
    out=$("$root/bin/sintonia-pki" "$work/pki" add operator 2>&1) && [ -f "$work/pki/identities/operator/permissions.p7s" ] &&
      ok "the installed sintonia-pki makes an identity from the installed roles" || no "sintonia-pki add operator: $out"
  else
    echo "skip the installed sintonia-pki's add (no openssl)"
  fi
}
