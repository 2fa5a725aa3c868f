#!/usr/bin/env python3
"""deploy.systemd_units: the installed systemd units are the launcher's plan, and systemd accepts them.

The units in <root><prefix>/lib/systemd/system were written at install time by
`cdpr-launch romp --print-plan --systemd` (cmake/CdprInstall.cmake). This test asks the installed
cdpr-launch for the same plan as JSON (`--print-plan --json --system-paths` with the options of
CdprInstall.cmake) and checks, per planned process, that
  - there is exactly one cdpr-<name>.service, and cdpr.target wants every one of them;
  - ExecStart is <prefix>/bin/<executable> + the planned arguments (${CDPR_PARTITION} expanded
    from the unit's Environment= default, as systemd does);
  - Restart=no for the drives' side (sim), Restart=on-failure for every other service, cdpr-safety
    without --auto-reset-at-start (latched after any restart);
  - Type=notify with a WatchdogSec, started After= the previous service of the plan;
  - the services with --rt-priority N: CPUSchedulingPolicy=fifo, CPUSchedulingPriority=N,
    LimitRTPRIO=N, LimitMEMLOCK=infinity;
and then runs `systemd-analyze verify` on every unit (with --root when the tree is a package root).

Usage: systemd_units_test.py --prefix /usr --root DIR     (a package unpacked into DIR)
       systemd_units_test.py --prefix DIR                 (a cmake --install prefix)
Exit: 0 pass, 1 fail, 77 skip (systemd-analyze not installed; a SKIP: line says so).
"""
import argparse
import json
import os
import re
import shlex
import shutil
import subprocess
import sys

# The options CdprInstall.cmake generates the units with.
PLAN_OPTIONS = ["--realtime", "--domain", "0", "--rt-priority", "80", "--record", "--require-reset",
                "--bind", "0.0.0.0", "--log-level", "info"]
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
    return condition


def parse_unit(path):
    """{section: {key: [values]}} of a unit file."""
    sections = {}
    current = None
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if not line or line.startswith("#") or line.startswith(";"):
                continue
            if line.startswith("[") and line.endswith("]"):
                current = sections.setdefault(line[1:-1], {})
                continue
            key, _, value = line.partition("=")
            current.setdefault(key.strip(), []).append(value.strip())
    return sections


def one(unit, section, key):
    values = unit.get(section, {}).get(key, [])
    return values[-1] if values else None


def exec_start(unit):
    """ExecStart split as systemd does for our units, with ${VAR} from Environment= and $$ / %% unescaped."""
    environment = dict(v.split("=", 1) for v in unit["Service"].get("Environment", []))
    words = shlex.split(one(unit, "Service", "ExecStart"))
    expanded = []
    for word in words:
        word = re.sub(r"(?<!\$)\$\{([A-Za-z_][A-Za-z0-9_]*)\}", lambda m: environment.get(m.group(1), ""), word)
        expanded.append(word.replace("$$", "$").replace("%%", "%"))
    return expanded


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--prefix", required=True, help="install prefix the units name (ExecStart=<prefix>/bin/...)")
    parser.add_argument("--root", default="", help="filesystem root the prefix lives under (an unpacked package)")
    options = parser.parse_args()
    analyze = shutil.which("systemd-analyze")
    if not analyze:
        print("SKIP: systemd-analyze not installed (Debian package systemd)")
        return 77
    root = os.path.abspath(options.root) if options.root else ""
    prefix = options.prefix
    unit_dir = f"{root}{prefix}/lib/systemd/system"
    launcher = f"{root}{prefix}/bin/cdpr-launch"
    check(os.path.isdir(unit_dir), f"no {unit_dir}")
    if failures:
        print("FAIL: " + failures[0])
        return 1

    env = {k: v for k, v in os.environ.items() if k not in ("CDPR_DOMAIN", "CYCLONEDDS_URI", "CDPR_HMI_DIR")}
    result = subprocess.run([launcher, "romp", "--print-plan", "--json", "--system-paths", "--prefix", prefix]
                            + PLAN_OPTIONS, env=env, capture_output=True, text=True, timeout=60)
    if result.returncode != 0:
        print(f"FAIL: {launcher} --print-plan --json --system-paths: exit {result.returncode}: {result.stderr}")
        return 1
    plan = json.loads(result.stdout)["services"]
    # With --root the launcher ran from the unpacked tree: its HMI and cell paths are under the root.
    for service in plan:
        service["arguments"] = [a[len(root):] if root and a.startswith(root + "/") else a for a in service["arguments"]]
    names = [s["name"] for s in plan]
    print("plan: " + ", ".join(names))

    units = sorted(f for f in os.listdir(unit_dir) if f.startswith("cdpr"))
    expected_units = sorted([f"{s['executable']}.service" for s in plan] + ["cdpr.target"])
    check(units == expected_units, f"units {units} != plan {expected_units}")

    target = parse_unit(os.path.join(unit_dir, "cdpr.target")) if "cdpr.target" in units else {}
    wanted = " ".join(target.get("Unit", {}).get("Wants", [])).split()
    previous = None
    for service in plan:
        name = f"{service['executable']}.service"
        path = os.path.join(unit_dir, name)
        if not os.path.exists(path):
            continue
        unit = parse_unit(path)
        check(name in wanted, f"cdpr.target does not want {name}")
        expected = [f"{prefix}/bin/{service['executable']}"] + service["arguments"]
        actual = exec_start(unit)
        check(actual == expected, f"{name}: ExecStart differs from the plan\n  unit: {actual}\n  plan: {expected}")
        check(one(unit, "Service", "Type") == "notify", f"{name}: Type is not notify (sd_notify READY)")
        check((one(unit, "Service", "WatchdogSec") or "").endswith("s"), f"{name}: no WatchdogSec")
        restart = one(unit, "Service", "Restart")
        if service["name"] == "sim":
            check(restart == "no", f"{name}: the drives' side must not restart by itself (Restart={restart})")
        else:
            check(restart == "on-failure", f"{name}: Restart={restart}, expected on-failure")
        if service["name"] == "safety":
            check("--auto-reset-at-start" not in actual, f"{name}: resets itself at start: a restart would clear the latch")
        after = " ".join(unit.get("Unit", {}).get("After", [])).split()
        if previous:
            check(previous in after, f"{name}: not started after {previous} (plan order)")
        previous = name
        args = service["arguments"]
        if "--rt-priority" in args:
            priority = args[args.index("--rt-priority") + 1]
            check(one(unit, "Service", "CPUSchedulingPolicy") == "fifo", f"{name}: realtime without CPUSchedulingPolicy=fifo")
            check(one(unit, "Service", "CPUSchedulingPriority") == priority, f"{name}: CPUSchedulingPriority != {priority}")
            check(one(unit, "Service", "LimitRTPRIO") == priority, f"{name}: LimitRTPRIO != {priority}")
            check(one(unit, "Service", "LimitMEMLOCK") == "infinity", f"{name}: LimitMEMLOCK is not infinity")
        else:
            check(one(unit, "Service", "CPUSchedulingPolicy") is None, f"{name}: SCHED_FIFO without --rt-priority")
    realtime = [s["name"] for s in plan if "--rt-priority" in s["arguments"]]
    check(sorted(realtime) == ["control", "estimation", "safety", "sim", "trajectory"],
          f"realtime services {realtime}: expected the loop services")

    # systemd's own check of every unit (syntax, ExecStart executables, dependencies).
    command = [analyze]
    if root:
        command.append(f"--root={root}")
    command += ["verify", "--man=no", "--generators=no"]
    command += [f"{prefix}/lib/systemd/system/{u}" if root else os.path.join(unit_dir, u) for u in units]
    verify = subprocess.run(command, capture_output=True, text=True, timeout=120)
    output = (verify.stdout + verify.stderr).strip()
    check(verify.returncode == 0, f"systemd-analyze verify failed ({verify.returncode}):\n{output}")
    # Warnings about our units (not about the host's) count as failures too.
    ours = [line for line in output.splitlines() if "cdpr" in line]
    check(not ours, "systemd-analyze verify reports:\n  " + "\n  ".join(ours))
    print(f"systemd-analyze verify: {len(units)} units, exit {verify.returncode}" + (f"\n{output}" if output else ""))

    for failure in failures:
        print("FAIL: " + failure)
    if failures:
        return 1
    print(f"PASS: {len(units)} units equal the launcher's plan and pass systemd-analyze verify")
    return 0


if __name__ == "__main__":
    sys.exit(main())
