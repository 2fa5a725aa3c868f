#!/usr/bin/env bash
# deploy.install_*: `cmake --install` of the build tree into a prefix, and the installed tree used
# as an integrator does, with the build tree's executables not on PATH.
#
#   install_test.sh install BUILD PREFIX    install, check the FHS layout (executables, cells, XMLs,
#                                           programs, security templates, HMI, units, CMake package)
#   install_test.sh lockstep PREFIX         PREFIX/bin/cdpr-launch romp --lockstep --headless --program
#                                           FILE from an empty directory: the cell, XML and executables
#                                           come from PREFIX; the report is complete
#   install_test.sh package PREFIX SOURCE   a user's own tool (tests/deploy/consumer) built with
#                                           find_package(cdpr) against PREFIX and run
# Exit: 0 pass, 1 fail.
set -uo pipefail
fail() { echo "FAIL: $*" >&2; exit 1; }
mode=$1
shift

# Only the system's directories on PATH: nothing of the build tree is found by name.
clean_env() { env -i HOME="${HOME:-/root}" PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$@"; }

case "$mode" in
install)
  build=$1 prefix=$2
  rm -rf "$prefix"
  cmake --install "$build" --prefix "$prefix" >"$prefix.log" 2>&1 || { tail -20 "$prefix.log"; fail "cmake --install"; }
  for exe in cdpr cdpr-launch cdpr-sim cdpr-safety cdpr-estimation cdpr-control cdpr-trajectory cdpr-recorder cdpr-gateway; do
    [[ -x "$prefix/bin/$exe" ]] || fail "$prefix/bin/$exe not installed"
  done
  for file in share/cdpr/cells/romp.textproto share/cdpr/cells/rowc.textproto share/cdpr/cyclonedds/local.xml \
      share/cdpr/cyclonedds/compose.xml share/cdpr/programs/romp-test-trajectory.ngc \
      share/cdpr/security/governance.xml share/cdpr/security/writers.txt share/cdpr/security/permissions.xml.in \
      share/cdpr/security/cyclonedds-security.xml.in share/cdpr/debian/postinst \
      lib/cmake/cdpr/cdprConfig.cmake lib/cmake/cdpr/cdprConfigVersion.cmake lib/cmake/cdpr/cdprTargets.cmake \
      lib/libcdpr_core_model.a include/cdpr/model/cell_model.hpp share/doc/cdpr/install.md \
      lib/systemd/system/cdpr.target; do
    [[ -f "$prefix/$file" ]] || fail "$prefix/$file not installed"
  done
  [[ -x "$prefix/share/cdpr/security/make-certs.sh" ]] || fail "make-certs.sh not executable"
  if [[ -f "$build/hmi/dist/index.html" ]]; then
    [[ -f "$prefix/share/cdpr/hmi/index.html" ]] || fail "the built HMI is not installed in share/cdpr/hmi"
  else
    echo "NOTE: the HMI is not part of this build (hmi/node_modules missing): share/cdpr/hmi not checked"
  fi
  units=$(ls "$prefix/lib/systemd/system"/cdpr-*.service 2>/dev/null | wc -l)
  [[ "$units" -eq 7 ]] || fail "expected 7 service units in lib/systemd/system, found $units"
  grep -q "^ExecStart=$prefix/bin/cdpr-sim " "$prefix/lib/systemd/system/cdpr-sim.service" ||
    fail "cdpr-sim.service does not start $prefix/bin/cdpr-sim"
  # Nothing of the build or source tree is referenced by the installed units.
  if grep -l "$build/services\|$build/gateway\|/deploy/" "$prefix/lib/systemd/system"/* >/dev/null; then
    fail "an installed unit refers to the build or source tree"
  fi
  echo "PASS: installed into $prefix ($(find "$prefix" -type f | wc -l) files)"
  ;;
lockstep)
  prefix=$1
  [[ -x "$prefix/bin/cdpr-launch" ]] || fail "$prefix/bin/cdpr-launch missing (deploy.install first)"
  work=$(mktemp -d "${TMPDIR:-/tmp}/cdpr-installed.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  cd "$work" || fail "cd $work"
  # The plan of the installed launcher: every file from the prefix.
  plan=$(clean_env "$prefix/bin/cdpr-launch" romp --print-plan --run-dir "$work/run") || fail "--print-plan failed"
  echo "$plan" | grep -q -- "--cell $prefix/share/cdpr/cells/romp.textproto " ||
    fail "the installed launcher does not take the cell from $prefix: $plan"
  if [[ -f "$prefix/share/cdpr/hmi/index.html" ]]; then
    echo "$plan" | grep -q -- "--hmi-dir $prefix/share/cdpr/hmi" || fail "the HMI is not taken from $prefix: $plan"
  fi
  # A short program (0.1 m up from home and back, about 5 s of drive time) keeps the test within its
  # budget; romp-test-trajectory (60 s of drive time) runs the same way.
  cat >"$work/up-and-back.ngc" <<'NGC'
(installed tree check: 0.1 m up from the ROMP home pose and back)
G21 G90 G61
G1 X0 Y-120 Z1617.5 F6000
G4 P0
G1 Z1517.5
M2
NGC
  domain=$((150 + $$ % 80))
  clean_env "$prefix/bin/cdpr-launch" romp --lockstep --headless --program "$work/up-and-back.ngc" --domain "$domain" \
    --partition "installed-$$" --run-dir "$work/run" --report "$work/report.json" --log-level warn \
    >"$work/launch.log" 2>&1
  code=$?
  if [[ $code -ne 0 ]]; then
    tail -30 "$work/launch.log"
    for log in "$work"/run/*.log; do echo "--- $log"; tail -5 "$log"; done
    fail "the installed cdpr-launch exited $code"
  fi
  python3 - "$work/report.json" "$prefix" "$work/run" <<'EOF' || fail "report incomplete"
import json, sys
report = json.load(open(sys.argv[1]))
missing = [k for k in ("completed", "end_reason", "program", "drive_time_s", "services", "tension_n",
                       "cartesian_error_m", "safety_events") if k not in report]
assert not missing, f"report lacks {missing}"
assert report["completed"] is True, f"not completed: {report['end_reason']}"
assert report["end_reason"] == "program completed", report["end_reason"]
assert report["program"] == "up-and-back.ngc", report["program"]
assert report["drive_time_s"] > 2.0, report["drive_time_s"]
services = sorted(report["services"])
assert services == ["control", "estimation", "launcher", "safety", "sim", "trajectory"], services
assert not report["tension_n"]["any_slack"], "slack cable"
print(f"report: completed, drive time {report['drive_time_s']:.1f} s, realtime factor {report['realtime_factor']:.2f}, "
      f"tension {min(report['tension_n']['min']):.0f}..{max(report['tension_n']['max']):.0f} N")
EOF
  echo "PASS: a lockstep program ran from $prefix with no build tree on PATH"
  ;;
package)
  prefix=$1 source=$2
  work=$(mktemp -d "${TMPDIR:-/tmp}/cdpr-consumer.XXXXXX")
  trap 'rm -rf "$work"' EXIT
  clean_env cmake -S "$source/tests/deploy/consumer" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" 2>&1 || { cat "$work/configure.log"; fail "configure"; }
  grep -q "cdpr_DIR:PATH=$prefix/lib/cmake/cdpr" "$work/build/CMakeCache.txt" || fail "cdpr not found in $prefix"
  clean_env cmake --build "$work/build" >"$work/build.log" 2>&1 || { tail -30 "$work/build.log"; fail "build"; }
  if grep -q "$source/services" "$work/build/compile_commands.json" 2>/dev/null; then
    fail "the consumer compiled against the source tree's headers"
  fi
  output=$("$work/build/cable_lengths") || fail "cable_lengths failed: $output"
  echo "$output"
  echo "$output" | grep -q "^PASS" || fail "cable_lengths did not pass"
  echo "PASS: find_package(cdpr) -> cdpr::core from $prefix"
  ;;
*)
  fail "unknown mode $mode"
  ;;
esac
