#!/usr/bin/env python3
"""deploy.compose_*: deploy/compose.yaml runs exactly the processes of the launcher's plan.

One source of truth: `cdpr-launch CELL --print-plan --json` (services/launcher/src/service_plan.cpp)
gives the processes and their command lines. For each cell (romp, rowc) the compose file, rendered
with CELL=<cell> (by `docker-compose config` when installed, else by PyYAML + ${VAR:-default}
interpolation here), must have one service per planned process whose `command` is the planned
executable followed by the planned arguments, with the container paths:

    cell file   /etc/cdpr/cell.textproto          run dir  /var/lib/cdpr/run
    tokens      /run/secrets/gateway_tokens       HMI      /opt/cdpr/share/cdpr/hmi
    domain 0, partition = the cell name, safety with --require-reset (see compose.yaml)

The plan is printed with --container-paths; a launcher without that option gets its host cell
path replaced by /etc/cdpr/cell.textproto, and only that. Also checked: the Cyclone XML (unicast
peers = the compose service names), the cell and XML mounts, CYCLONEDDS_URI, the gateway port,
address and token secret (off loopback the token is mandatory), the recorder's volume, health
checks, restart policies (sim never restarted automatically) and the DDS Security overlay
deploy/compose.security.yaml (each service its own identity of deploy/security/writers.txt).

Usage: compose_test.py --launcher PATH --source DIR [--cells romp,rowc] [--renderer auto|pyyaml]
Exit: 0 pass, 1 fail, 77 skip (a clear SKIP: line says why).
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

CELL_PATH = "/etc/cdpr/cell.textproto"
RUN_DIR = "/var/lib/cdpr/run"
TOKENS = "/run/secrets/gateway_tokens"
HMI_DIR = "/opt/cdpr/share/cdpr/hmi"
XML_PATH = "/etc/cdpr/cyclonedds/compose.xml"
SKIP = 77

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)
    return condition


def skip(message):
    print("SKIP: " + message)
    sys.exit(SKIP)


def interpolate(value, env):
    """${VAR}, ${VAR:-default}, ${VAR-default} and $$ as docker compose does."""
    if isinstance(value, dict):
        return {k: interpolate(v, env) for k, v in value.items()}
    if isinstance(value, list):
        return [interpolate(v, env) for v in value]
    if not isinstance(value, str):
        return value

    def replace(match):
        if match.group(0) == "$$":
            return "$"
        name, op, default = match.group(1), match.group(2), match.group(3) or ""
        current = env.get(name)
        if op == ":-":
            return current if current else default
        if op == "-":
            return current if current is not None else default
        return current or ""

    return re.sub(r"\$\$|\$\{([A-Za-z_][A-Za-z0-9_]*)(?:(:-|-)([^}]*))?\}", replace, value)


def render(compose_file, cell, renderer):
    env = dict(os.environ, CELL=cell)
    tool = shutil.which("docker-compose") if renderer != "pyyaml" else None
    if tool:
        result = subprocess.run([tool, "-f", compose_file, "config"], env=env, capture_output=True, text=True,
                                timeout=120)
        if result.returncode != 0:
            failures.append(f"docker-compose config (CELL={cell}) failed: {result.stderr.strip()}")
            return None, "docker-compose"
        import yaml  # docker-compose depends on python3-yaml
        return yaml.safe_load(result.stdout), "docker-compose config"
    try:
        import yaml
    except ImportError:
        skip("neither docker-compose nor PyYAML (python3-yaml) is installed: cannot read deploy/compose.yaml")
    with open(compose_file) as f:
        document = yaml.safe_load(f)  # anchors and << merge keys resolved by PyYAML
    document = {k: v for k, v in document.items() if not k.startswith("x-")}
    return interpolate(document, env), "PyYAML (docker-compose not installed)"


def launcher_supports(launcher, option):
    result = subprocess.run([launcher, "--help"], capture_output=True, text=True, timeout=60)
    return option in result.stdout


def plan(launcher, source, cell, container_paths):
    arguments = [launcher, cell, "--print-plan", "--json", "--run-dir", RUN_DIR, "--tokens", TOKENS,
                 "--domain", "0", "--require-reset", "--record", "--bind", "0.0.0.0"]
    if container_paths:
        arguments.append("--container-paths")
    env = {k: v for k, v in os.environ.items() if k not in ("CDPR_DOMAIN", "CYCLONEDDS_URI")}
    env["CDPR_HMI_DIR"] = HMI_DIR  # taken as is by the launcher (the HMI need not be built here)
    result = subprocess.run(arguments, env=env, capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        failures.append(f"{' '.join(arguments)}: exit {result.returncode}: {result.stderr.strip()}")
        return None
    services = json.loads(result.stdout)["services"]
    host_cell = os.path.realpath(os.path.join(source, "deploy", "cells", cell + ".textproto"))
    for service in services:
        args = service["arguments"]
        for i, value in enumerate(args):
            if i > 0 and args[i - 1] == "--cell" and os.path.realpath(value) == host_cell:
                args[i] = CELL_PATH
    return services


def command_of(service):
    command = service.get("command")
    if isinstance(command, str):
        import shlex
        command = shlex.split(command)
    return [str(c) for c in command or []]


def check_cell(compose, planned, cell, source):
    services = compose.get("services", {})
    names = [s["name"] for s in planned]
    check(sorted(services) == sorted(names), f"[{cell}] compose services {sorted(services)} != plan {sorted(names)}")
    for entry in planned:
        name = entry["name"]
        service = services.get(name)
        if service is None:
            continue
        expected = [entry["executable"]] + entry["arguments"]
        actual = command_of(service)
        check(actual == expected, f"[{cell}] {name}: command differs from the plan\n  compose: {actual}\n  plan:    {expected}")
        environment = service.get("environment", {})
        if isinstance(environment, list):
            environment = dict(e.split("=", 1) for e in environment)
        check(environment.get("CYCLONEDDS_URI") == "file://" + XML_PATH, f"[{cell}] {name}: CYCLONEDDS_URI is not file://{XML_PATH}")
        volumes = [v if isinstance(v, str) else f"{v.get('source')}:{v.get('target')}" for v in service.get("volumes", [])]
        check(any(v.split(":")[1] == CELL_PATH and v.split(":")[0].endswith(f"cells/{cell}.textproto") for v in volumes),
              f"[{cell}] {name}: deploy/cells/{cell}.textproto not mounted at {CELL_PATH} ({volumes})")
        check(any(v.split(":")[1] == XML_PATH and v.split(":")[0].endswith("cyclonedds/compose.xml") for v in volumes),
              f"[{cell}] {name}: deploy/cyclonedds/compose.xml not mounted at {XML_PATH}")
        health = service.get("healthcheck", {})
        check(bool(health.get("test")) and not health.get("disable", False), f"[{cell}] {name}: no health check")
        check(service.get("restart") in ("no", "on-failure:3", "on-failure"),
              f"[{cell}] {name}: restart policy {service.get('restart')!r} (always/unless-stopped would fight the latch)")
        if "--tokens" in entry["arguments"]:
            tokens = entry["arguments"][entry["arguments"].index("--tokens") + 1]
            check(tokens == TOKENS, f"[{cell}] {name}: tokens {tokens} not the secret path {TOKENS}")
            secrets = [s if isinstance(s, str) else s.get("source") for s in service.get("secrets", [])]
            check("gateway_tokens" in secrets, f"[{cell}] {name}: secret gateway_tokens not given")
        if "--port" in entry["arguments"]:
            port = entry["arguments"][entry["arguments"].index("--port") + 1]
            published = [str(p) if not isinstance(p, dict) else f"{p.get('published')}:{p.get('target')}"
                         for p in service.get("ports", [])]
            check(any(p.split(":")[-1].split("/")[0] == port for p in published), f"[{cell}] {name}: port {port} not published ({published})")
    gateway = next((s for s in planned if s["name"] == "gateway"), None)
    if gateway:
        args = gateway["arguments"]
        bind = args[args.index("--bind") + 1] if "--bind" in args else "127.0.0.1"
        check(bind == "0.0.0.0", f"[{cell}] gateway binds {bind}: the published port reaches nothing in its container")
        check("--tokens" in args, f"[{cell}] gateway off loopback without --tokens")
    recorder = services.get("recorder")
    if check(recorder is not None, f"[{cell}] no recorder service"):
        volumes = [v if isinstance(v, str) else f"{v.get('source')}:{v.get('target')}" for v in recorder.get("volumes", [])]
        check(any(v.split(":")[0] == "cdpr-recordings" or v.split(":")[0].endswith("_cdpr-recordings") for v in volumes),
              f"[{cell}] recorder: no cdpr-recordings volume ({volumes})")
    sim = services.get("sim", {})
    check(sim.get("restart") == "no", f"[{cell}] sim must not be restarted automatically (restart: {sim.get('restart')!r})")
    safety = next((s for s in planned if s["name"] == "safety"), None)
    if safety:
        check("--auto-reset-at-start" not in safety["arguments"], f"[{cell}] safety resets itself at start: restarts would clear the latch")
    check("gateway_tokens" in compose.get("secrets", {}), f"[{cell}] top-level secret gateway_tokens missing")


def check_cyclonedds_xml(source, service_names):
    path = os.path.join(source, "deploy", "cyclonedds", "compose.xml")
    root = ET.parse(path).getroot()
    ns = {"c": "https://cdds.io/config"}
    peers = sorted(p.get("address") for p in root.iterfind(".//c:Discovery/c:Peers/c:Peer", ns))
    check(peers == sorted(service_names), f"compose.xml unicast peers {peers} != compose services {sorted(service_names)}")
    multicast = root.find(".//c:General/c:AllowMulticast", ns)
    check(multicast is not None and multicast.text.strip() == "false", "compose.xml allows multicast")


def check_security_overlay(source, service_names):
    """deploy/compose.security.yaml: every service gets its own identity (deploy/security/writers.txt)."""
    path = os.path.join(source, "deploy", "compose.security.yaml")
    if not os.path.exists(path):
        return
    try:
        import yaml
    except ImportError:
        print("NOTE: PyYAML not installed, compose.security.yaml not checked")
        return
    with open(path) as f:
        overlay = yaml.safe_load(f).get("services", {})
    with open(os.path.join(source, "deploy", "security", "writers.txt")) as f:
        identities = {line.split(":")[0].strip() for line in f if ":" in line and not line.lstrip().startswith("#")}
    check(sorted(overlay) == sorted(service_names), f"compose.security.yaml services {sorted(overlay)} != {sorted(service_names)}")
    for name, service in overlay.items():
        uri = (service.get("environment") or {}).get("CYCLONEDDS_URI", "")
        check(uri == f"file://{XML_PATH},file:///etc/cdpr/security/{name}.xml",
              f"compose.security.yaml {name}: CYCLONEDDS_URI {uri!r} is not the network XML + its own identity")
        check(name in identities, f"compose.security.yaml {name}: no identity {name} in deploy/security/writers.txt")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--launcher", required=True)
    parser.add_argument("--source", required=True)
    parser.add_argument("--cells", default="romp,rowc")
    parser.add_argument("--renderer", choices=["auto", "pyyaml"], default="auto",
                        help="pyyaml: do not use docker-compose even when installed")
    options = parser.parse_args()
    if not os.access(options.launcher, os.X_OK):
        skip(f"{options.launcher} is not built (target cdpr-launch)")
    compose_file = os.path.join(options.source, "deploy", "compose.yaml")
    container_paths = launcher_supports(options.launcher, "--container-paths")
    if not container_paths:
        print("NOTE: cdpr-launch has no --container-paths: the plan's host cell path is mapped to " + CELL_PATH)
    all_names = set()
    for cell in options.cells.split(","):
        compose, how = render(compose_file, cell, options.renderer)
        planned = plan(options.launcher, options.source, cell, container_paths)
        if compose is None or planned is None:
            continue
        print(f"[{cell}] compose rendered by {how}; plan: " + ", ".join(s["name"] for s in planned))
        check_cell(compose, planned, cell, options.source)
        all_names |= set(compose.get("services", {}))
    check_cyclonedds_xml(options.source, all_names)
    check_security_overlay(options.source, all_names)
    for failure in failures:
        print("FAIL: " + failure)
    if failures:
        return 1
    print("PASS: deploy/compose.yaml matches the launcher plan for " + options.cells)
    return 0


if __name__ == "__main__":
    sys.exit(main())
