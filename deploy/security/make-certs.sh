#!/usr/bin/env bash
# Creates the DDS Security material of a cell deployment (test / lab grade: keys unencrypted).
#
# Usage: deploy/security/make-certs.sh [--gateway-tls-only] OUT_DIR
#   --gateway-tls-only   only the gateway's HTTPS/WSS material (section 4), no DDS identities
#
# Writes into OUT_DIR:
#   identity_ca.pem, identity_ca_key.pem         identity CA (self-signed, EC P-256)
#   permissions_ca.pem, permissions_ca_key.pem   permissions CA (self-signed, EC P-256)
#   governance.p7s                                governance.xml signed by the permissions CA
#   <name>/cert.pem, key.pem                      identity of each line of writers.txt (sim,
#                                                 control, ..., monitor, intruder), signed by the identity CA
#   <name>/permissions.xml, permissions.p7s       its permissions (permissions.xml.in), signed
#   <name>.xml                                    its Cyclone DDS <Security> section
#   env/<name>.env                                CYCLONEDDS_URI=<network xml>,file://OUT/<name>.xml
#   tls_ca.pem, tls_ca_key.pem                    CA of the gateway's HTTPS/WSS (browsers and panel
#                                                 PCs trust tls_ca.pem)
#   gateway-tls/cert.pem, key.pem                 the gateway's server certificate (--tls-cert, --tls-key),
#                                                 subjectAltName = CDPR_GATEWAY_TLS_NAMES
#   gateway-tls/clients/<name>/cert.pem, key.pem  client certificates of fixed panel PCs
#                                                 (cdpr-gateway --tls-client-ca OUT_DIR/tls_ca.pem)
#
# Environment:
#   CDPR_SECURITY_PARTITIONS  DDS partitions the identities may use, space separated, fnmatch
#                             patterns allowed (default "romp rowc": partitions are the cell name)
#   CDPR_SECURITY_DIR         where OUT_DIR is seen by the processes (default: OUT_DIR itself;
#                             e.g. /etc/cdpr/security in a container)
#   CDPR_SECURITY_NETWORK_XML network configuration put first in env/<name>.env (default: the
#                             checked-in deploy/cyclonedds/local.xml)
#   CDPR_SECURITY_DAYS        validity of certificates and permissions (default 3650)
#   CDPR_GATEWAY_TLS_NAMES    DNS names and IP addresses of the gateway, space separated
#                             (default "localhost 127.0.0.1 ::1 gateway")
#   CDPR_GATEWAY_TLS_CLIENTS  names of the panel PC client certificates (default "panel")
#
# A service picks it up through CYCLONEDDS_URI (services/runtime domain_config.hpp), e.g.
#   CYCLONEDDS_URI=file://$PWD/deploy/cyclonedds/local.xml,file://OUT_DIR/sim.xml cdpr-sim ...
set -euo pipefail

tls_only=0
if [[ "${1:-}" == "--gateway-tls-only" ]]; then
  tls_only=1
  shift
fi
if [[ $# -ne 1 || "$1" == -* ]]; then
  echo "usage: $0 [--gateway-tls-only] OUT_DIR" >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "make-certs: openssl not found (deploy/install-deps.sh)" >&2; exit 3; }

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
mkdir -p "$1"
out=$(cd "$1" && pwd)
seen_dir=${CDPR_SECURITY_DIR:-$out}
partitions=${CDPR_SECURITY_PARTITIONS:-romp rowc}
network_xml=${CDPR_SECURITY_NETWORK_XML:-$(cd "$here/../cyclonedds" && pwd)/local.xml}
days=${CDPR_SECURITY_DAYS:-3650}
umask 077

log() { echo "make-certs: $*" >&2; }
quiet() { "$@" >/dev/null 2>"$out/.openssl.err" || { cat "$out/.openssl.err" >&2; log "failed: $*"; exit 1; }; }

new_key() { quiet openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1"; }

new_ca() {  # name file-stem subject
  new_key "$out/$1_key.pem"
  quiet openssl req -x509 -new -key "$out/$1_key.pem" -out "$out/$1.pem" -days "$days" -subj "$2" \
    -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
}

sign_smime() {  # in out
  quiet openssl smime -sign -in "$1" -text -out "$2" -signer "$out/permissions_ca.pem" \
    -inkey "$out/permissions_ca_key.pem"
}

xml_list() {  # tag indent items...
  local tag=$1 indent=$2
  shift 2
  local item
  for item in "$@"; do printf '%s<%s>%s</%s>\n' "$indent" "$tag" "$item" "$tag"; done
}

# 4. The gateway's HTTPS/WSS: its own CA, a server certificate for the names it is reached by, and
#    client certificates for panel PCs. TLS 1.2+ with EC P-256 keys (every current browser).
make_gateway_tls() {
  local names=${CDPR_GATEWAY_TLS_NAMES:-localhost 127.0.0.1 ::1 gateway}
  local clients=${CDPR_GATEWAY_TLS_CLIENTS:-panel}
  if [[ ! -f "$out/tls_ca.pem" ]]; then
    new_ca tls_ca "/C=DE/O=CDPR Cell/OU=Deployment/CN=CDPR Gateway TLS CA"
  fi
  local dir="$out/gateway-tls" san="" name first=""
  mkdir -p "$dir/clients"
  for name in $names; do
    [[ -z "$first" ]] && first=$name
    if [[ "$name" =~ ^[0-9.]+$ || "$name" == *:* ]]; then san+="${san:+,}IP:$name"; else san+="${san:+,}DNS:$name"; fi
  done
  if [[ ! -f "$dir/cert.pem" ]]; then
    new_key "$dir/key.pem"
    quiet openssl req -new -key "$dir/key.pem" -out "$dir/cert.csr" -subj "/C=DE/O=CDPR Cell/OU=Gateway/CN=$first"
    printf 'subjectAltName=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=serverAuth\n' \
      "$san" >"$dir/cert.ext"
    quiet openssl x509 -req -in "$dir/cert.csr" -CA "$out/tls_ca.pem" -CAkey "$out/tls_ca_key.pem" \
      -CAcreateserial -days "$days" -extfile "$dir/cert.ext" -out "$dir/cert.pem"
    rm -f "$dir/cert.csr" "$dir/cert.ext"
  fi
  for name in $clients; do
    local client="$dir/clients/$name"
    mkdir -p "$client"
    [[ -f "$client/cert.pem" ]] && continue
    new_key "$client/key.pem"
    quiet openssl req -new -key "$client/key.pem" -out "$client/cert.csr" -subj "/C=DE/O=CDPR Cell/OU=Panels/CN=$name"
    printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\nextendedKeyUsage=clientAuth\n' \
      >"$client/cert.ext"
    quiet openssl x509 -req -in "$client/cert.csr" -CA "$out/tls_ca.pem" -CAkey "$out/tls_ca_key.pem" \
      -CAcreateserial -days "$days" -extfile "$client/cert.ext" -out "$client/cert.pem"
    rm -f "$client/cert.csr" "$client/cert.ext"
  done
  log "gateway TLS: $dir/cert.pem for $names; clients: $clients (CA $out/tls_ca.pem)"
}

if ((tls_only)); then
  make_gateway_tls
  rm -f "$out/.openssl.err" "$out"/*.srl
  chmod -R go-w "$out"
  exit 0
fi

# 1. The two CAs (kept if present: re-running adds identities without invalidating the others).
if [[ ! -f "$out/identity_ca.pem" ]]; then
  new_ca identity_ca "/C=DE/O=CDPR Cell/OU=Deployment/CN=CDPR Identity CA"
fi
if [[ ! -f "$out/permissions_ca.pem" ]]; then
  new_ca permissions_ca "/C=DE/O=CDPR Cell/OU=Deployment/CN=CDPR Permissions CA"
fi

# 2. Governance.
cp "$here/governance.xml" "$out/governance.xml"
sign_smime "$out/governance.xml" "$out/governance.p7s"

not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
read -r -a partition_list <<<"$partitions"
partitions_xml=$(xml_list partition "            " "${partition_list[@]}")

# 3. One identity per line of writers.txt.
mkdir -p "$out/env"
count=0
while IFS= read -r line; do
  line=${line%%#*}
  [[ -z "${line//[[:space:]]/}" ]] && continue
  name=${line%%:*}
  name=${name//[[:space:]]/}
  read -r -a topics <<<"${line#*:}"
  [[ "${topics[*]}" == "-" ]] && topics=()
  dir="$out/$name"
  mkdir -p "$dir"
  if [[ ! -f "$dir/cert.pem" ]]; then
    new_key "$dir/key.pem"
    quiet openssl req -new -key "$dir/key.pem" -out "$dir/cert.csr" -subj "/C=DE/O=CDPR Cell/OU=Services/CN=cdpr-$name"
    quiet openssl x509 -req -in "$dir/cert.csr" -CA "$out/identity_ca.pem" -CAkey "$out/identity_ca_key.pem" \
      -CAcreateserial -days "$days" -out "$dir/cert.pem"
    rm -f "$dir/cert.csr"
  fi
  subject=$(openssl x509 -noout -subject -nameopt RFC2253 -in "$dir/cert.pem")
  subject=${subject#subject=}
  if ((${#topics[@]})); then
    publish=$(printf '        <publish>\n          <topics>\n%s\n          </topics>\n          <partitions>\n%s\n          </partitions>\n        </publish>' \
      "$(xml_list topic "            " "${topics[@]}")" "$partitions_xml")
  else
    publish="        <!-- no publish rule: this identity may not write any topic -->"
  fi
  text=$(<"$here/permissions.xml.in")
  text=${text//@NAME@/$name}
  text=${text//@SUBJECT@/$subject}
  text=${text//@NOT_BEFORE@/$not_before}
  text=${text//@NOT_AFTER@/$not_after}
  text=${text//@PUBLISH@/$publish}
  text=${text//@PARTITIONS@/$partitions_xml}
  printf '%s\n' "$text" >"$dir/permissions.xml"
  sign_smime "$dir/permissions.xml" "$dir/permissions.p7s"
  sed -e "s|@NAME@|$name|g" -e "s|@DIR@|$seen_dir|g" "$here/cyclonedds-security.xml.in" >"$out/$name.xml"
  echo "CYCLONEDDS_URI=file://$network_xml,file://$seen_dir/$name.xml" >"$out/env/$name.env"
  count=$((count + 1))
done <"$here/writers.txt"
make_gateway_tls
rm -f "$out/.openssl.err" "$out"/*.srl
chmod -R go-w "$out"
log "$count identities in $out (partitions: $partitions)"
