#!/usr/bin/env bash
# Tests sintonia-pki in a scratch directory: certificates, signatures, permissions contents, the CRL,
# rotation, bad names and bundles. Exit status: 0 pass, 1 fail, 77 skipped (no openssl).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
pki=$here/sintonia-pki
command -v openssl >/dev/null || { echo "pki_test.sh: SKIPPED, openssl not found" >&2; exit 77; }
work=$(mktemp -d "${TMPDIR:-/tmp}/sintonia-pki-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
d=$work/pki
failures=0
ok() { echo "ok   $*"; }
no() { echo "FAIL $*" >&2; failures=$((failures + 1)); }
check() {  # DESCRIPTION COMMAND...: passes when COMMAND succeeds
  local what=$1
  shift
  if "$@" >"$work/out" 2>&1; then ok "$what"; else no "$what"; sed 's/^/     /' "$work/out" >&2; fi
}
refuse() {  # DESCRIPTION COMMAND...: passes when COMMAND fails
  local what=$1
  shift
  if "$@" >"$work/out" 2>&1; then no "$what (it succeeded)"; else ok "$what"; fi
}

parses() {
  if command -v xmllint >/dev/null; then
    xmllint --noout "$1"
  else
    python3 -c 'import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])' "$1"
  fi
}
p7s_matches() {  # X.p7s X.xml: signed by the permissions CA, and its content is X.xml
  openssl smime -verify -CAfile "$d/permissions_ca.pem" -in "$1" -text -out "$work/content" 2>/dev/null &&
    tr -d '\r' <"$work/content" | cmp -s - "$2"
}
cert_is() {  # CERT NAME: P-256 key, subject CN=NAME,O=Sintonia,C=PT
  local text
  text=$(openssl x509 -in "$1" -noout -text)
  [[ $text == *"ASN1 OID: prime256v1"* ]] || return 1
  [ "$(openssl x509 -in "$1" -noout -subject -nameopt RFC2253)" = "subject=CN=$2,O=Sintonia,C=PT" ]
}
serial() { openssl x509 -in "$1" -noout -serial; }
crl_ok() { openssl verify -crl_check -CAfile "$d/identity_ca.pem" -CRLfile "$d/identity_ca.crl" "$1"; }

# --- add -----------------------------------------------------------------------------------------
check "add operator-alice tuner controller" "$pki" "$d" add operator-alice tuner controller
for n in operator-alice tuner controller; do
  c=$d/identities/$n
  check "$n: certificate verifies against identity_ca.pem" openssl verify -CAfile "$d/identity_ca.pem" "$c/cert.pem"
  check "$n: prime256v1, subject CN=$n,O=Sintonia,C=PT" cert_is "$c/cert.pem" "$n"
  check "$n: permissions.p7s signed by the permissions CA, content = permissions.xml" p7s_matches "$c/permissions.p7s" "$c/permissions.xml"
  check "$n: permissions.xml parses" parses "$c/permissions.xml"
  check "$n: key.pem is 0600" test "$(stat -c %a "$c/key.pem")" = 600
  refuse "$n: certificate does not verify against permissions_ca.pem" openssl verify -CAfile "$d/permissions_ca.pem" "$c/cert.pem"
done
check "governance.p7s signed by the permissions CA, content = governance.xml" p7s_matches "$d/governance.p7s" "$d/governance.xml"
check "governance.xml parses" parses "$d/governance.xml"
check "the CRL is signed by the identity CA" openssl crl -in "$d/identity_ca.crl" -noout -CAfile "$d/identity_ca.pem"
check "private/ is 0700, CA keys 0600" test "$(stat -c %a "$d/private" "$d/private/identity_ca.key" "$d/private/permissions_ca.key" | tr '\n' ' ')" = "700 600 600 "
refuse "the two CAs differ" cmp -s "$d/identity_ca.pem" "$d/permissions_ca.pem"

perm=$d/identities/operator-alice/permissions.xml
flat=$(tr -d ' \n' <"$perm")
in_block() {  # FLAT_XML ELEMENT TOPIC PARTITION: TOPIC is in an ELEMENT block for exactly PARTITION
  local re="<$2><topics>(<topic>[^<]*</topic>)*<topic>$3</topic>(<topic>[^<]*</topic>)*</topics><partitions><partition>$4</partition></partitions></$2>"
  [[ $1 =~ $re ]]
}
check "operator: sintonia/gains/request published in *.from.operator-alice" in_block "$flat" publish sintonia/gains/request '\*\.from\.operator-alice'
refuse "operator: sintonia/gains/request not published in *" in_block "$flat" publish sintonia/gains/request '\*'
check "operator: sintonia/gains/reply subscribed in *" in_block "$flat" subscribe sintonia/gains/reply '\*'
pubs=$(printf '%s' "$flat" | grep -o '<publish>.*</publish>' || true)
check "operator: no publish of sintonia/gains/reply" test -n "$pubs" -a "${pubs/sintonia\/gains\/reply/}" = "$pubs"
refuse "operator: no request topic published in partition *" grep -q "request</topic></topics><partitions><partition>\*</partition></partitions></publish>" <<<"$flat"
check "tuner: serves sintonia/tuning (subscribes its requests in *)" grep -q '<subscribe><topics>.*<topic>sintonia/tuning/request</topic>' <<<"$flat$(tr -d ' \n' <"$d/identities/tuner/permissions.xml")"
check "tuner: subject_name CN=tuner,O=Sintonia,C=PT" grep -q '<subject_name>CN=tuner,O=Sintonia,C=PT</subject_name>' "$d/identities/tuner/permissions.xml"

# --- re-run add ----------------------------------------------------------------------------------
cp -p "$d"/identity_ca.pem "$d"/permissions_ca.pem "$d"/private/identity_ca.key "$d"/private/permissions_ca.key "$work/"
tuner_cert=$(cat "$d/identities/tuner/cert.pem")
check "add again, with a new name" "$pki" "$d" add tuner observer
for f in identity_ca.pem permissions_ca.pem; do check "$f unchanged" cmp "$work/$f" "$d/$f"; done
for f in identity_ca.key permissions_ca.key; do check "private/$f unchanged" cmp "$work/$f" "$d/private/$f"; done
check "tuner kept" test "$tuner_cert" = "$(cat "$d/identities/tuner/cert.pem")"
check "observer added, verifies" openssl verify -CAfile "$d/identity_ca.pem" "$d/identities/observer/cert.pem"
check "observer: permissions parse" parses "$d/identities/observer/permissions.xml"
refuse "observer: no <publish>" grep -q '<publish>' "$d/identities/observer/permissions.xml"
check "observer: subscribes sintonia/gains/state" grep -q '<topic>sintonia/gains/state</topic>' "$d/identities/observer/permissions.xml"

# --- bad input -----------------------------------------------------------------------------------
for bad in op.alice Operator nosuchrole-x "" operator- operator--x "$(printf 'operator-%060d' 0)"; do
  before=$(find "$d" | sort | md5sum)
  set +e
  "$pki" "$d" add "$bad" >/dev/null 2>&1
  rc=$?
  set -e
  check "bad name '$bad': exit 2" test "$rc" = 2
  check "bad name '$bad': nothing changed" test "$before" = "$(find "$d" | sort | md5sum)"
done
set +e
"$pki" "$work/fresh" add tuner op.alice >/dev/null 2>&1
rc=$?
set -e
check "one bad name among good ones: exit 2, no DIR created" test "$rc" = 2 -a ! -e "$work/fresh"
set +e
"$pki" --days x "$d" add tuner >/dev/null 2>&1
rc=$?
set -e
check "--days x: exit 2" test "$rc" = 2
check "--help: exit 0" "$pki" --help

# --- revoke --------------------------------------------------------------------------------------
ctl_serial=$(serial "$d/identities/controller/cert.pem")
cp "$d/identities/controller/cert.pem" "$work/controller.pem"
check "revoke controller" "$pki" "$d" revoke controller
refuse "controller's certificate fails the CRL check" crl_ok "$work/controller.pem"
for n in operator-alice tuner observer; do check "$n passes the CRL check" crl_ok "$d/identities/$n/cert.pem"; done
check "controller moved to revoked/controller-${ctl_serial#serial=}" test -e "$d/revoked/controller-${ctl_serial#serial=}/cert.pem" -a ! -e "$d/identities/controller"
set +e
"$pki" "$d" revoke controller >/dev/null 2>&1
rc=$?
set -e
check "revoke a name that is not there: exit 2" test "$rc" = 2

# --- rotate --------------------------------------------------------------------------------------
old=$(serial "$d/identities/tuner/cert.pem")
cp "$d/identities/tuner/cert.pem" "$work/tuner-old.pem"
cp "$d/identities/tuner/key.pem" "$work/tuner-old.key"
check "rotate tuner" "$pki" --days 30 "$d" rotate tuner
new=$(serial "$d/identities/tuner/cert.pem")
check "tuner: new serial ($old -> $new)" test "$old" != "$new"
refuse "tuner: new key" cmp -s "$work/tuner-old.key" "$d/identities/tuner/key.pem"
check "tuner: new certificate passes the CRL check" crl_ok "$d/identities/tuner/cert.pem"
refuse "tuner: old certificate fails the CRL check" crl_ok "$work/tuner-old.pem"
check "tuner: new permissions signed" p7s_matches "$d/identities/tuner/permissions.p7s" "$d/identities/tuner/permissions.xml"
check "controller still revoked" test "$(crl_ok "$work/controller.pem" 2>&1 | grep -c 'revoked')" -ge 1

# --- bundle --------------------------------------------------------------------------------------
b=$work/bundle
check "bundle for operator-alice and tuner" "$pki" "$d" bundle "$b" operator-alice tuner
for f in identity_ca.pem permissions_ca.pem identity_ca.crl governance.p7s identities/tuner/cert.pem identities/tuner/key.pem \
  identities/tuner/permissions.p7s identities/operator-alice/key.pem; do
  check "bundle has $f" cmp "$d/$f" "$b/$f"
done
check "bundle has no private/ nor other identities" test ! -e "$b/private" -a ! -e "$b/identities/observer"
leak=0
for k in "$b"/* "$b"/identities/*/*; do
  [ -f "$k" ] || continue
  if cmp -s "$k" "$d/private/identity_ca.key" || cmp -s "$k" "$d/private/permissions_ca.key"; then leak=1; fi
done
check "bundle holds no CA private key" test "$leak" = 0
check "bundle keeps key.pem 0600" test "$(stat -c %a "$b/identities/tuner/key.pem")" = 600
set +e
"$pki" "$d" bundle "$d/private/x" tuner >/dev/null 2>&1
rc=$?
set -e
check "bundle into DIR/private refused (exit 2)" test "$rc" = 2 -a ! -e "$d/private/x"

# --- README's roles table is roles.conf's ---------------------------------------------------------
# render_roles ROLES_FILE: the Markdown table of README.md's "Roles" section.
render_roles() {
  local line cur="" key order=() k
  local -A g=()
  while IFS= read -r line || [ -n "$line" ]; do
    line=${line%%#*}
    line=${line#"${line%%[![:space:]]*}"}
    line=${line%"${line##*[![:space:]]}"}
    if [[ $line =~ ^\[([a-z0-9]+)\]$ ]]; then
      cur=${BASH_REMATCH[1]}
      order+=("$cur")
    elif [[ $line =~ ^([a-z]+)[[:space:]]*=[[:space:]]*(.*)$ ]]; then
      key="$cur:${BASH_REMATCH[1]}"
      g[$key]="${g[$key]:+${g[$key]} }${BASH_REMATCH[2]}"
    fi
  done <"$1"
  echo "| role | requests | serves | publishes | subscribes |"
  echo "|---|---|---|---|---|"
  for cur in "${order[@]}"; do
    printf '| %s |' "$cur"
    for k in requests serves publishes subscribes; do
      local -a w=()
      read -r -a w <<<"${g[$cur:$k]:-}"
      printf ' '
      [ ${#w[@]} -eq 0 ] || printf '`%s` ' "${w[@]}"
      printf '|'
    done
    echo
  done
}
render_roles "$here/roles.conf" >"$work/table"
missing=$(grep -cvxF -f "$here/README.md" "$work/table" || true)
check "README.md's roles table is the one roles.conf renders" test "$missing" = 0

if [ "$failures" -gt 0 ]; then
  echo "pki_test.sh: $failures check(s) failed" >&2
  exit 1
fi
echo "pki_test.sh: all checks passed"
