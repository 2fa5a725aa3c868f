#!/usr/bin/env bash
# security.make_certs: deploy/security/make-certs.sh OUT creates a consistent DDS Security set.
# Usage: make_certs_test.sh MAKE_CERTS OUT_DIR
set -euo pipefail
make_certs=$1
out=$2
rm -rf "$out"
fail() { echo "FAIL: $*" >&2; exit 1; }

CDPR_SECURITY_PARTITIONS="romp rowc" timeout 240 bash "$make_certs" "$out"

writers=$(dirname "$make_certs")/writers.txt
for f in identity_ca.pem permissions_ca.pem governance.p7s; do [[ -s "$out/$f" ]] || fail "$f missing"; done
openssl smime -verify -in "$out/governance.p7s" -CAfile "$out/permissions_ca.pem" -out /dev/null 2>/dev/null ||
  fail "governance.p7s not signed by the permissions CA"

names=$(sed -e 's/#.*//' "$writers" | awk -F: 'NF>1 {gsub(/ /,"",$1); print $1}')
for n in sim control trajectory estimation safety gateway recorder intruder; do
  grep -qx "$n" <<<"$names" || fail "writers.txt has no identity $n"
done
for n in $names; do
  openssl verify -CAfile "$out/identity_ca.pem" "$out/$n/cert.pem" >/dev/null || fail "$n: certificate not from the identity CA"
  openssl smime -verify -in "$out/$n/permissions.p7s" -CAfile "$out/permissions_ca.pem" -out "$out/$n/verified.xml" 2>/dev/null ||
    fail "$n: permissions.p7s not signed by the permissions CA"
  subject=$(openssl x509 -noout -subject -nameopt RFC2253 -in "$out/$n/cert.pem"); subject=${subject#subject=}
  grep -qF "<subject_name>$subject</subject_name>" "$out/$n/verified.xml" || fail "$n: subject $subject not in its permissions"
  grep -q "<partition>romp</partition>" "$out/$n/verified.xml" || fail "$n: partition romp missing"
  grep -qF "file:$out/$n/permissions.p7s" "$out/$n.xml" || fail "$n.xml does not point at its permissions"
  [[ -s "$out/env/$n.env" ]] || fail "env/$n.env missing"
done

# Writer rules: only control publishes DriveCommand, only safety SafetyState, sim the drive topics,
# the intruder nothing.
publishers_of() {
  for n in $names; do
    # topics inside <publish> ... </publish> only
    if sed -n '/<publish>/,/<\/publish>/p' "$out/$n/verified.xml" | grep -q "<topic>$1</topic>"; then echo "$n"; fi
  done | tr '\n' ' ' | sed 's/ $//'
}
[[ "$(publishers_of DriveCommand)" == "control" ]] || fail "DriveCommand writers: '$(publishers_of DriveCommand)'"
[[ "$(publishers_of SafetyState)" == "safety" ]] || fail "SafetyState writers: '$(publishers_of SafetyState)'"
for t in DriveState CableTension SimTruth; do
  [[ "$(publishers_of $t)" == "sim" ]] || fail "$t writers: '$(publishers_of $t)'"
done
if grep -q "<publish>" "$out/intruder/verified.xml"; then fail "the intruder may publish"; fi
if grep -q "<topic>\*</topic>" <(for n in $names; do sed -n '/<publish>/,/<\/publish>/p' "$out/$n/verified.xml"; done); then
  fail "a wildcard publish rule"
fi
echo "security.make_certs: $(wc -w <<<"$names") identities, signatures and writer rules OK"
