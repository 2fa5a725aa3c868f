#!/usr/bin/env bash
# netns.cell_across_hosts: the cell on three "hosts" (network namespaces) of one machine.
#
#   drives  (cdpr-sim, lockstep)        10.231.0.1  bridge br0 (the "switch" lives here)
#   control (cdpr-control [+ estimation, trajectory when built; safety with CDPR_NETNS_WITH_SAFETY=1])
#                                       10.231.0.2  veth vc <-> vcb@br0
#   observer (cdpr_dds_peer)            10.231.0.3  veth vo <-> vob@br0
#
# Cyclone DDS: no multicast, unicast peers by address (one generated XML per host, naming its
# interface). Checks that
#   1. the cell runs across the hosts: from the observer host, 300 consecutive DriveStates with every
#      drive enabled, no STO, no brake (so control's DriveCommands reach the drives);
#   2. when the control host's link goes down (ip link set vc down), the drives stop by themselves:
#      from the drives host, DriveState with STO and every brake engaged, within 20 s.
# Skips (exit 77) where network namespaces are not permitted. Every wait is bounded; the trap
# always kills the processes it started and deletes the namespaces.
#
# Usage: netns_cell_test.sh BUILD_DIR SOURCE_DIR PEER_EXECUTABLE [CELL]
set -uo pipefail
build=$1
source=$2
peer=$3
cell=${4:-romp}
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*" >&2; exit 1; }

[[ -x "$build/services/sim/cdpr-sim" ]] || fail "cdpr-sim not built ($build/services/sim/cdpr-sim)"
[[ -x "$build/services/control/cdpr-control" ]] || fail "cdpr-control not built"
[[ -x "$peer" ]] || fail "observer $peer not built"
command -v ip >/dev/null || skip "iproute2 (ip) not installed"

tag="cdpr$$"
ns_drives="$tag-drives"
ns_control="$tag-control"
ns_observer="$tag-obs"
work=$(mktemp -d "${TMPDIR:-/tmp}/cdpr-netns.XXXXXX")
pids=()

cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
  sleep 1
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; done
  for ns in "$ns_drives" "$ns_control" "$ns_observer"; do ip netns del "$ns" 2>/dev/null; done
  if [[ "${CDPR_NETNS_KEEP:-0}" != "1" ]]; then rm -rf "$work"; else echo "logs kept in $work"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# Permission probe (a container without CAP_SYS_ADMIN / CAP_NET_ADMIN, a non-root user).
if ! ip netns add "$ns_drives" 2>"$work/probe.err"; then
  skip "network namespaces not permitted for $(id -un): $(head -1 "$work/probe.err")"
fi
ip netns add "$ns_control" && ip netns add "$ns_observer" || fail "ip netns add"
setup() {
  set -e
  for ns in "$ns_drives" "$ns_control" "$ns_observer"; do ip -n "$ns" link set lo up; done
  ip -n "$ns_drives" link add br0 type bridge
  ip -n "$ns_drives" addr add 10.231.0.1/24 dev br0
  ip -n "$ns_drives" link set br0 up
  ip link add "${tag}c" type veth peer name "${tag}cb"
  ip link set "${tag}c" netns "$ns_control" name vc
  ip link set "${tag}cb" netns "$ns_drives" name vcb
  ip link add "${tag}o" type veth peer name "${tag}ob"
  ip link set "${tag}o" netns "$ns_observer" name vo
  ip link set "${tag}ob" netns "$ns_drives" name vob
  for port in vcb vob; do
    ip -n "$ns_drives" link set "$port" master br0
    ip -n "$ns_drives" link set "$port" up
  done
  ip -n "$ns_control" addr add 10.231.0.2/24 dev vc
  ip -n "$ns_control" link set vc up
  ip -n "$ns_observer" addr add 10.231.0.3/24 dev vo
  ip -n "$ns_observer" link set vo up
}
if ! (setup) 2>"$work/setup.err"; then
  if grep -qi "operation not permitted\|not supported" "$work/setup.err"; then
    skip "veth/bridge not permitted: $(head -1 "$work/setup.err")"
  fi
  fail "network setup: $(cat "$work/setup.err")"
fi
# Links up (bridge ports take a moment to forward). No ping needed: a TCP connect to a closed port
# of a reachable host is refused at once; an unreachable one times out.
reachable() {  # ns address
  local out
  out=$(ip netns exec "$1" timeout 2 bash -c "exec 3<>/dev/tcp/$2/9" 2>&1) && return 0
  [[ "$out" == *refused* ]]
}
for i in $(seq 1 50); do
  reachable "$ns_control" 10.231.0.1 && reachable "$ns_observer" 10.231.0.1 && break
  sleep 0.2
done
reachable "$ns_control" 10.231.0.1 || fail "control host cannot reach the drives host"
reachable "$ns_observer" 10.231.0.2 || fail "observer host cannot reach the control host"

# One Cyclone XML per host: its interface, unicast peers by address, no multicast.
write_xml() {  # file interface
  cat >"$1" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces><NetworkInterface name="$2"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>9</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="10.231.0.1"/>
        <Peer address="10.231.0.2"/>
        <Peer address="10.231.0.3"/>
      </Peers>
      <SPDPInterval>1s</SPDPInterval>
      <LeaseDuration>5s</LeaseDuration>
    </Discovery>
    <Tracing><Verbosity>warning</Verbosity><OutputFile>stderr</OutputFile></Tracing>
  </Domain>
</CycloneDDS>
EOF
}
write_xml "$work/drives.xml" br0
write_xml "$work/control.xml" vc
write_xml "$work/observer.xml" vo

domain=$((1 + $$ % 200))
partition="$cell-netns-$$"
cell_file="$source/deploy/cells/$cell.textproto"
mass=$(awk '/mass_kg:/ {print $2; exit}' "$cell_file")
common=(--cell "$cell_file" --domain "$domain" --partition "$partition" --log-level info)

run_in() {  # ns xml name command...
  local ns=$1 xml=$2 name=$3
  shift 3
  ip netns exec "$ns" env -u CDPR_CYCLONEDDS_CONFIG -u CDPR_DOMAIN CYCLONEDDS_URI="file://$xml" "$@" \
    >"$work/$name.stdout.log" 2>"$work/$name.stderr.log" </dev/null &
  pids+=($!)
}
dump_logs() {
  local f
  for f in "$work"/*.log; do echo "--- $(basename "$f")"; tail -15 "$f"; done >&2
}

run_in "$ns_drives" "$work/drives.xml" sim "$build/services/sim/cdpr-sim" "${common[@]}" \
  --mode lockstep --lockstep-timeout-ms 200 --lockstep-start-timeout-ms 60000
run_in "$ns_control" "$work/control.xml" control "$build/services/control/cdpr-control" "${common[@]}" \
  --architecture PCE --known-mass "$mass"
started="sim control"
# estimation and trajectory (the setpoint source) join the control host when built. cdpr-safety only
# with CDPR_NETNS_WITH_SAFETY=1: it may stop the drives by itself before the link is cut (a tension
# limit while control settles), which this test would take for a failure of the cut check.
extra_services="estimation trajectory"
[[ "${CDPR_NETNS_WITH_SAFETY:-0}" == "1" ]] && extra_services+=" safety"
for service in $extra_services; do
  exe="$build/services/$service/cdpr-$service"
  [[ -x "$exe" ]] || continue
  extra=()
  [[ "$service" == safety ]] && extra=(--auto-reset-at-start)
  run_in "$ns_control" "$work/control.xml" "$service" "$exe" "${common[@]}" "${extra[@]}"
  started+=" $service"
done
echo "netns: domain $domain, partition $partition; drives host: sim; control host: ${started#sim }"

# 1. The cell runs across the hosts (seen from the observer host).
if ! ip netns exec "$ns_observer" env CYCLONEDDS_URI="file://$work/observer.xml" timeout 150 \
    "$peer" --mode observe --domain "$domain" --partition "$partition" --until running --cycles 300 --seconds 120 \
    >"$work/observe-running.json" 2>"$work/observe-running.stderr.log"; then
  cat "$work/observe-running.json"
  dump_logs
  fail "the cell did not run across the namespaces (300 healthy cycles seen from the observer host)"
fi
echo "running: $(cat "$work/observe-running.json")"

# 2. Cut the control host's link: the drives must go to STO + brakes (seen from the drives host).
ip -n "$ns_control" link set vc down
echo "netns: control host link down"
if ! ip netns exec "$ns_drives" env CYCLONEDDS_URI="file://$work/drives.xml" timeout 40 \
    "$peer" --mode observe --domain "$domain" --partition "$partition" --until stopped --seconds 20 \
    >"$work/observe-stopped.json" 2>"$work/observe-stopped.stderr.log"; then
  cat "$work/observe-stopped.json"
  dump_logs
  fail "the drives did not brake (STO + every brake) within 20 s of the control host's link going down"
fi
echo "stopped: $(cat "$work/observe-stopped.json")"
grep -q '"sto": true' "$work/observe-stopped.json" || fail "no STO"
grep -q '"all_brakes": true' "$work/observe-stopped.json" || fail "brakes not all engaged"
kill -0 "${pids[0]}" 2>/dev/null || fail "cdpr-sim died instead of braking"
echo "PASS: cell across 3 namespaces, drives braked after the control host's link went down"
