#!/usr/bin/env bash
# gateway_netns_tls: cdpr-gateway on an address that is not loopback, inside a network namespace
# this test makes (a veth pair, both ends in the namespace, 10.231.9.1 and 10.231.9.2):
#   1. plain HTTP/WebSocket there is refused at start (exit 1, the reason names the address);
#   2. with --allow-plaintext it starts and warns in its log;
#   3. with --tls-cert/--tls-key (deploy/security/make-certs.sh, subjectAltName 10.231.9.1) a TLS
#      client from 10.231.9.2 that trusts the test CA is served (HTTP 200), and a plaintext request
#      to the same port gets no HTTP answer.
# Usage: netns_tls_test.sh GATEWAY_TEST_SERVER MAKE_CERTS
# Skips (77) where network namespaces are not permitted. Every wait is bounded.
set -uo pipefail
server=$1
make_certs=$2
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }
command -v ip >/dev/null || skip "iproute2 (ip) not installed"
command -v openssl >/dev/null || skip "openssl not installed"
[[ -x "$server" ]] || fail "$server is not built"

work=$(mktemp -d /tmp/cdpr-gateway-netns.XXXXXX)
ns="cdprgw$$"
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null; done
  wait 2>/dev/null
  ip netns del "$ns" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
if ! ip netns add "$ns" 2>"$work/probe.err"; then
  skip "network namespaces not permitted for $(id -un): $(head -1 "$work/probe.err")"
fi
{
  ip -n "$ns" link set lo up &&
    ip -n "$ns" link add va type veth peer name vb &&
    ip -n "$ns" addr add 10.231.9.1/24 dev va &&
    ip -n "$ns" addr add 10.231.9.2/24 dev vb &&
    ip -n "$ns" link set va up && ip -n "$ns" link set vb up
} 2>"$work/setup.err" || skip "veth not permitted: $(head -1 "$work/setup.err")"
in_ns() { ip netns exec "$ns" "$@"; }

token="t-$(openssl rand -hex 16)"
printf 'operator olga %s\n' "$token" >"$work/tokens"
chmod 600 "$work/tokens"

# Waits (<= 10 s) for the log line; prints the port.
wait_listening() {  # log scheme
  local i
  for i in $(seq 100); do
    if grep -qE "listening on $2://10\.231\.9\.1:[0-9]+" "$1"; then
      grep -oE "listening on $2://10\.231\.9\.1:[0-9]+" "$1" | head -1 | sed 's/.*://'
      return 0
    fi
    sleep 0.1
  done
  return 1
}

# 1. Plain HTTP on a non-loopback address: refused at start.
in_ns timeout 10 "$server" --bind 10.231.9.1 --port 0 --tokens "$work/tokens" >"$work/plain.log" 2>&1
code=$?
[[ $code -eq 1 ]] || fail "plain HTTP on 10.231.9.1: exit $code, expected 1: $(tail -3 "$work/plain.log")"
grep -q "plain HTTP/WebSocket on 10.231.9.1 (not a loopback address) refused" "$work/plain.log" ||
  fail "no reason in the log: $(tail -3 "$work/plain.log")"
echo "ok: plain HTTP on 10.231.9.1 refused: $(grep -o 'plain HTTP.*' "$work/plain.log" | head -1)"

# 2. --allow-plaintext: starts, says so.
in_ns "$server" --bind 10.231.9.1 --port 0 --tokens "$work/tokens" --allow-plaintext >"$work/allowed.log" 2>&1 &
pids+=($!)
port=$(wait_listening "$work/allowed.log" http) || fail "--allow-plaintext did not start: $(tail -3 "$work/allowed.log")"
grep -q "PLAIN HTTP/WebSocket on 10.231.9.1 (--allow-plaintext)" "$work/allowed.log" || fail "no plaintext warning logged"
echo "ok: --allow-plaintext serves http://10.231.9.1:$port and warns"
kill "${pids[-1]}"

# 3. TLS on the same address.
CDPR_GATEWAY_TLS_NAMES="10.231.9.1" bash "$make_certs" --gateway-tls-only "$work/certs" >/dev/null 2>&1 ||
  fail "make-certs.sh --gateway-tls-only failed"
in_ns "$server" --bind 10.231.9.1 --port 0 --tokens "$work/tokens" --tls-cert "$work/certs/gateway-tls/cert.pem" \
  --tls-key "$work/certs/gateway-tls/key.pem" >"$work/tls.log" 2>&1 &
pids+=($!)
port=$(wait_listening "$work/tls.log" https) || fail "TLS gateway did not start: $(tail -3 "$work/tls.log")"
request() { printf 'GET /api/session HTTP/1.1\r\nHost: 10.231.9.1:%s\r\nConnection: close\r\n\r\n' "$port"; }
answer=$(request | in_ns timeout 10 openssl s_client -quiet -ign_eof -connect "10.231.9.1:$port" \
  -CAfile "$work/certs/tls_ca.pem" -verify_return_error -verify_ip 10.231.9.1 2>"$work/s_client.err")
[[ "$answer" == "HTTP/1.1 200 OK"* ]] || fail "TLS client got: ${answer:0:80} / $(cat "$work/s_client.err") / $(tail -3 "$work/tls.log")"
echo "ok: a TLS client trusting the test CA is served on https://10.231.9.1:$port"
plain=$(in_ns timeout 5 bash -c "exec 3<>/dev/tcp/10.231.9.1/$port && printf 'GET /api/session HTTP/1.1\r\nHost: x\r\n\r\n' >&3 && timeout 3 cat <&3" 2>/dev/null | head -c 200 | tr -d '\0')
[[ "$plain" != *"HTTP/1.1 200"* && "$plain" != *"session"* ]] || fail "a plaintext request was answered: $plain"
grep -q "TLS handshake refused" "$work/tls.log" || fail "the plaintext attempt is not logged as a refused TLS handshake"
echo "ok: a plaintext request to the TLS port got no HTTP answer (logged: $(grep -o 'TLS handshake refused.*' "$work/tls.log" | head -1))"
echo "PASS"
