#!/usr/bin/env python3
"""deploy.compose_netns: deploy/compose.yaml run as it is, without a Docker daemon.

`docker-compose config` (CELL=romp) gives the services, their commands, environment, volumes,
secrets, published ports, health checks and restart policies. Each service ("container") runs its
command in its own network namespace, joined to the others by a veth link on a test bridge, the
compose service names resolvable through an /etc/hosts of the test (`ip netns exec NS` bind-mounts
/etc/netns/NS/hosts over /etc/hosts), the container paths mapped to the test's files:

    image /opt/cdpr (cmake --install output)  -> the install prefix (ctest fixture deploy.install)
    bind mounts ./cells/..., ./cyclonedds/...  -> deploy/cells/romp.textproto, deploy/cyclonedds/...
    named volumes cdpr-run, cdpr-recordings    -> directories of the test
    secret gateway_tokens (/run/secrets/...)    -> a token file of the test

A supervisor applies each service's restart policy as Docker does ("no": never; "on-failure:N": a
non-zero exit or a kill, at most N restarts). Then, in order:
  1. every service's health check (its `healthcheck.test`, run in its namespace) passes;
  2. from a client namespace, the HMI page (HTTP GET /) and the Foxglove WebSocket (upgrade with
     the operator token, subprotocol foxglove.websocket.v1, first message serverInfo) answer on the
     gateway's namespace address and its published port (a gateway on 127.0.0.1 fails here);
  3. a program runs: `cdpr safety reset`, `cdpr motion load` + `start` + `wait` of a short G-code
     program, run in the trajectory "container" as `docker compose exec` would;
  4. the control "container" is killed (SIGKILL): it is restarted per its policy and healthy again,
     the cell is latched (SafetyState not NORMAL, reset required) and stays so until `cdpr safety
     reset`, after which it is NORMAL;
  5. the sim "container" (restart: "no") is killed and is not restarted.
Recordings land in the recorder's volume.

Needs root (ip netns); skips (77) with a SKIP: line where namespaces are not permitted or
docker-compose is not installed. Every wait is bounded; all processes and namespaces are removed.

Usage: compose_netns_test.py --build DIR --source DIR --prefix DIR
"""
import argparse
import base64
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

SKIP = 77
SUBNET = "10.233.0"
CELL = "romp"
RT_PRIORITY = {"sim": 80, "control": 79, "safety": 78, "trajectory": 77, "estimation": 77}
SHORT_PROGRAM = """(compose check: 0.1 m up from the ROMP home pose and back)
G21 G90 G61
G1 X0 Y-120 Z1617.5 F6000
G4 P0
G1 Z1517.5
M2
"""


class Failure(Exception):
    pass


def run(command, **kwargs):
    return subprocess.run(command, capture_output=True, text=True, **kwargs)


def skip(message):
    print("SKIP: " + message)
    sys.exit(SKIP)


class Topology:
    """The namespaces, the bridge, the hosts files and the processes of the test."""

    def __init__(self, tag, names, work):
        self.tag = tag
        self.work = work
        self.switch = f"{tag}-sw"
        self.namespaces = {name: f"{tag}-{name}" for name in names}
        self.address = {name: f"{SUBNET}.{10 + i}" for i, name in enumerate(names)}
        self.created = []
        self.hosts_dirs = []

    def ns(self, name):
        return self.namespaces[name]

    def setup(self):
        probe = run(["ip", "netns", "add", self.switch])
        if probe.returncode != 0:
            skip(f"network namespaces not permitted: {probe.stderr.strip()}")
        self.created.append(self.switch)
        steps = [["ip", "-n", self.switch, "link", "set", "lo", "up"],
                 ["ip", "-n", self.switch, "link", "add", "br0", "type", "bridge"],
                 ["ip", "-n", self.switch, "link", "set", "br0", "up"]]
        for name, ns in self.namespaces.items():
            index = len(self.created)
            steps += [["ip", "netns", "add", ns]]
            steps += [["ip", "link", "add", f"{self.tag}v{index}", "type", "veth", "peer", "name", f"{self.tag}b{index}"],
                      ["ip", "link", "set", f"{self.tag}v{index}", "netns", ns, "name", "eth0"],
                      ["ip", "link", "set", f"{self.tag}b{index}", "netns", self.switch, "name", f"p{index}"],
                      ["ip", "-n", self.switch, "link", "set", f"p{index}", "master", "br0"],
                      ["ip", "-n", self.switch, "link", "set", f"p{index}", "up"],
                      ["ip", "-n", ns, "addr", "add", f"{self.address[name]}/24", "dev", "eth0"],
                      ["ip", "-n", ns, "link", "set", "eth0", "up"],
                      ["ip", "-n", ns, "link", "set", "lo", "up"]]
            for step in steps:
                result = run(step)
                if result.returncode != 0:
                    if "not permitted" in result.stderr.lower() or "not supported" in result.stderr.lower():
                        skip(f"veth/bridge not permitted: {result.stderr.strip()}")
                    raise Failure(f"{' '.join(step)}: {result.stderr.strip()}")
                if step[:3] == ["ip", "netns", "add"]:
                    self.created.append(step[3])
            steps = []
        # Every namespace resolves the compose service names (Docker's DNS in a compose network).
        hosts = "127.0.0.1 localhost\n" + "".join(f"{a} {n}\n" for n, a in self.address.items())
        for ns in self.namespaces.values():
            directory = f"/etc/netns/{ns}"
            os.makedirs(directory, exist_ok=True)
            self.hosts_dirs.append(directory)
            with open(f"{directory}/hosts", "w") as f:
                f.write(hosts)

    def teardown(self):
        for ns in reversed(self.created):
            run(["ip", "netns", "del", ns])
        for directory in self.hosts_dirs:
            shutil.rmtree(directory, ignore_errors=True)


class Container:
    """One compose service: its command in its namespace, restarted per its policy."""

    def __init__(self, name, ns, command, env, policy, work, rt_priority=0):
        self.name = name
        self.rt_priority = rt_priority
        self.ns = ns
        self.command = command
        self.env = env
        self.policy = policy
        self.work = work
        self.process = None
        self.starts = 0
        self.restarts = 0
        self.exits = []
        self.stopping = False
        self.lock = threading.Lock()

    def start(self):
        self.starts += 1
        log = open(os.path.join(self.work, f"{self.name}.{self.starts}.log"), "w")
        scheduling = ["chrt", "-f", str(self.rt_priority)] if self.rt_priority > 0 else []
        self.process = subprocess.Popen(["ip", "netns", "exec", self.ns] + scheduling + ["env", "-i"] +
                                        [f"{k}={v}" for k, v in self.env.items()] + self.command,
                                        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        cwd=self.work, start_new_session=True)

    def may_restart(self, code):
        if self.policy in ("no", None, ""):
            return False
        if self.policy == "always" or self.policy == "unless-stopped":
            return True
        if self.policy.startswith("on-failure"):
            limit = int(self.policy.split(":")[1]) if ":" in self.policy else None
            return code != 0 and (limit is None or self.restarts < limit)
        return False

    def poll(self):
        """Supervisor step: a process that ended is restarted when its policy says so."""
        with self.lock:
            if self.process is None or self.stopping:
                return
            code = self.process.poll()
            if code is None:
                return
            self.exits.append(code)
            if self.may_restart(code):
                time.sleep(0.1)  # Docker's first restart delay
                self.restarts += 1
                self.start()
            else:
                self.process = None

    def running(self):
        with self.lock:
            return self.process is not None and self.process.poll() is None

    def kill(self, sig):
        with self.lock:
            if self.process is not None:
                os.killpg(self.process.pid, sig)

    def stop(self):
        with self.lock:
            self.stopping = True
            if self.process is not None and self.process.poll() is None:
                os.killpg(self.process.pid, signal.SIGTERM)
        if self.process is not None:
            try:
                self.process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5)


def map_paths(value, mapping):
    """Container paths -> the test's paths, longest container prefix first (also file://..., lists)."""
    if "," in value:
        return ",".join(map_paths(v, mapping) for v in value.split(","))
    lead = "file://" if value.startswith("file://") else ""
    path = value[len(lead):]
    for container, host in sorted(mapping.items(), key=lambda item: -len(item[0])):
        if path == container or path.startswith(container + "/"):
            return lead + host + path[len(container):]
    return value


# The gateway speaks TLS in compose (the gateway_tls_* secrets): the client wraps its socket with a
# context that trusts only the test's own certificate (CA_FILE, set by main()).
CA_FILE = None


def tls_wrap(address):
    return ("import ssl\n"
            f"ctx=ssl.create_default_context(cafile={CA_FILE!r})\n"
            "ctx.check_hostname=False\n"
            f"s=ctx.wrap_socket(s,server_hostname='{address}')\n")


def http_get(ns, address, port, path="/"):
    script = ("import socket,sys\n"
              f"s=socket.create_connection(('{address}',{port}),timeout=5)\n" + tls_wrap(address) +
              f"s.sendall(b'GET {path} HTTP/1.1\\r\\nHost: {address}\\r\\nConnection: close\\r\\n\\r\\n')\n"
              "data=b''\n"
              "while True:\n"
              "    chunk=s.recv(65536)\n"
              "    if not chunk: break\n"
              "    data+=chunk\n"
              "sys.stdout.write(data.decode('latin-1'))\n")
    return run(["ip", "netns", "exec", ns, sys.executable, "-c", script], timeout=20)


def websocket_first_message(ns, address, port, token):
    """Upgrade with the token and the Foxglove subprotocol; print the status line and the first text frame."""
    key = base64.b64encode(os.urandom(16)).decode()
    script = ("import socket,sys,json\n"
              f"s=socket.create_connection(('{address}',{port}),timeout=10)\n" + tls_wrap(address) +
              f"s.sendall(('GET /?token={token} HTTP/1.1\\r\\nHost: {address}:{port}\\r\\nUpgrade: websocket\\r\\n'\n"
              f"  'Connection: Upgrade\\r\\nSec-WebSocket-Key: {key}\\r\\nSec-WebSocket-Version: 13\\r\\n'\n"
              "  'Sec-WebSocket-Protocol: foxglove.websocket.v1\\r\\n\\r\\n').encode())\n"
              "buf=b''\n"
              "while b'\\r\\n\\r\\n' not in buf:\n"
              "    chunk=s.recv(4096)\n"
              "    if not chunk: break\n"
              "    buf+=chunk\n"
              "head,_,rest=buf.partition(b'\\r\\n\\r\\n')\n"
              "print(head.split(b'\\r\\n')[0].decode())\n"
              "def need(n):\n"
              "    global rest\n"
              "    while len(rest)<n:\n"
              "        chunk=s.recv(65536)\n"
              "        if not chunk: raise SystemExit('closed')\n"
              "        rest+=chunk\n"
              "need(2)\n"
              "op=rest[0]&15; n=rest[1]&127; off=2\n"
              "if n==126: need(4); n=int.from_bytes(rest[2:4],'big'); off=4\n"
              "elif n==127: need(10); n=int.from_bytes(rest[2:10],'big'); off=10\n"
              "need(off+n)\n"
              "print(op)\n"
              "print(rest[off:off+n].decode('utf-8','replace'))\n")
    return run(["ip", "netns", "exec", ns, sys.executable, "-c", script], timeout=30)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--build", required=True)
    parser.add_argument("--source", required=True)
    parser.add_argument("--prefix", required=True, help="cmake --install output (the image's /opt/cdpr)")
    options = parser.parse_args()
    if os.geteuid() != 0:
        skip("needs root for ip netns")
    if not shutil.which("ip"):
        skip("iproute2 (ip) not installed")
    compose_tool = shutil.which("docker-compose")
    if not compose_tool:
        skip("docker-compose (v1, deploy/install-deps.sh) not installed: cannot render deploy/compose.yaml")
    prefix = os.path.abspath(options.prefix)
    if not os.access(os.path.join(prefix, "bin", "cdpr-gateway"), os.X_OK):
        raise Failure(f"{prefix}/bin/cdpr-gateway missing (ctest fixture deploy.install)")
    if not os.path.exists(os.path.join(prefix, "share", "cdpr", "hmi", "index.html")):
        raise Failure(f"{prefix}/share/cdpr/hmi/index.html missing: the HMI is not built (npm ci in hmi/)")

    work = tempfile.mkdtemp(prefix="cdpr-compose-netns.")
    tokens_file = os.path.join(work, "gateway.tokens")
    operator_token = os.urandom(16).hex()
    with open(tokens_file, "w") as f:
        f.write(f"operator operator {operator_token}\nmaintainer maintainer {os.urandom(16).hex()}\n")
    os.chmod(tokens_file, 0o600)
    # The gateway's TLS certificate and key (compose's gateway_tls_* secrets), self-signed here.
    global CA_FILE
    tls_cert, tls_key = os.path.join(work, "gateway-cert.pem"), os.path.join(work, "gateway-key.pem")
    made = run(["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes",
                "-days", "2", "-subj", "/CN=gateway", "-addext", "subjectAltName=DNS:gateway",
                "-keyout", tls_key, "-out", tls_cert], timeout=60)
    if made.returncode != 0:
        raise Failure(f"openssl could not make the test certificate: {made.stderr.strip()}")
    os.chmod(tls_key, 0o600)
    CA_FILE = tls_cert
    env = dict(os.environ, CELL=CELL, CDPR_GATEWAY_TOKENS=tokens_file, CDPR_GATEWAY_TLS_CERT=tls_cert,
               CDPR_GATEWAY_TLS_KEY=tls_key)
    rendered = run([compose_tool, "-f", os.path.join(options.source, "deploy", "compose.yaml"), "config"], env=env,
                   timeout=120)
    if rendered.returncode != 0:
        raise Failure(f"docker-compose config: {rendered.stderr.strip()}")
    import yaml  # docker-compose depends on python3-yaml
    compose = yaml.safe_load(rendered.stdout)
    services = compose["services"]
    names = list(services)
    print("compose services: " + ", ".join(names))

    # Container paths -> test paths.
    volumes_dir = os.path.join(work, "volumes")
    mapping = {"/opt/cdpr": prefix}
    for name, service in services.items():
        for volume in service.get("volumes", []):
            source, target = (volume.split(":")[:2] if isinstance(volume, str)
                              else (volume.get("source"), volume.get("target")))
            if not source.startswith("/"):  # a named volume
                source = os.path.join(volumes_dir, source)
                os.makedirs(source, exist_ok=True)
            mapping.setdefault(target, source)
        for secret in service.get("secrets", []):
            secret_name = secret if isinstance(secret, str) else secret.get("source")
            mapping[f"/run/secrets/{secret_name}"] = compose["secrets"][secret_name]["file"]
    print("paths: " + ", ".join(f"{c} -> {h}" for c, h in sorted(mapping.items())))

    # The loop services under SCHED_FIFO, as on a cell PC (the systemd units' priorities): this
    # machine also runs builds and other tests, and a realtime cell at normal priority misses its
    # 10 ms DriveCommand deadline there within seconds. CDPR_COMPOSE_NETNS_RT=0: normal scheduling.
    rt = os.environ.get("CDPR_COMPOSE_NETNS_RT", "1") == "1" and run(["chrt", "-f", "1", "true"]).returncode == 0
    print("scheduling: " + ("SCHED_FIFO " + ", ".join(f"{n} {p}" for n, p in RT_PRIORITY.items()) if rt
                            else "normal (SCHED_FIFO not permitted or disabled)"))
    tag = f"cc{os.getpid() % 100000}"
    topology = Topology(tag, names + ["client"], work)
    containers = {}
    stop_supervisor = threading.Event()
    try:
        topology.setup()
        image_path = f"{prefix}/bin:/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"  # Dockerfile PATH
        for name, service in services.items():
            environment = service.get("environment", {})
            if isinstance(environment, list):
                environment = dict(e.split("=", 1) for e in environment)
            container_env = {"PATH": image_path, "HOME": "/root"}
            container_env.update({k: map_paths(str(v), mapping) for k, v in environment.items()})
            command = service["command"]
            command = command.split() if isinstance(command, str) else command
            command = [map_paths(str(c), mapping) for c in command]
            command[0] = shutil.which(command[0], path=image_path) or command[0]
            containers[name] = Container(name, topology.ns(name), command, container_env,
                                         str(service.get("restart", "no")), work, RT_PRIORITY.get(name, 0) if rt else 0)

        def supervise():
            while not stop_supervisor.is_set():
                for container in containers.values():
                    container.poll()
                time.sleep(0.1)

        for container in containers.values():
            container.start()
        threading.Thread(target=supervise, daemon=True).start()

        def exec_in(name, command, timeout=60):
            """`docker compose exec NAME command`: the container's namespace and environment."""
            container = containers[name]
            full = [map_paths(str(c), mapping) for c in command]
            full[0] = shutil.which(full[0], path=container.env["PATH"]) or full[0]
            return run(["ip", "netns", "exec", container.ns, "env", "-i"] +
                       [f"{k}={v}" for k, v in container.env.items()] + full, timeout=timeout, cwd=work)

        def healthy(name):
            test = services[name]["healthcheck"]["test"]
            if test[0] in ("CMD", "CMD-SHELL"):
                test = test[1:]
            return exec_in(name, test, timeout=30).returncode == 0

        def wait_healthy(label, deadline_s=90):
            deadline = time.monotonic() + deadline_s
            pending = list(names)
            while pending and time.monotonic() < deadline:
                pending = [n for n in pending if not healthy(n)]
                if pending:
                    time.sleep(1)
            if pending:
                raise Failure(f"{label}: not healthy within {deadline_s} s: {pending}")

        def safety_status():
            result = exec_in("trajectory", ["cdpr", "safety", "status", "--json", "--cell", "/etc/cdpr/cell.textproto",
                                            "--domain", "0", "--partition", CELL])
            if result.returncode != 0:
                raise Failure(f"cdpr safety status: {result.stdout}{result.stderr}")
            return json.loads(result.stdout)

        def reset():
            result = exec_in("trajectory", ["cdpr", "safety", "reset", "--operator", "compose-test", "--cell",
                                            "/etc/cdpr/cell.textproto", "--domain", "0", "--partition", CELL])
            return result

        # 1. Health checks.
        started = time.monotonic()
        wait_healthy("start")
        print(f"1. every health check passes ({time.monotonic() - started:.1f} s after start)")

        # 2. HMI page and Foxglove WebSocket on the gateway's namespace address, from the client.
        gateway_address = topology.address["gateway"]
        published = [str(p) if not isinstance(p, dict) else f"{p.get('published')}:{p.get('target')}"
                     for p in services["gateway"].get("ports", [])]
        port = int(published[0].split(":")[-1].split("/")[0])
        page = http_get(topology.ns("client"), gateway_address, port)
        if not page.stdout.startswith("HTTP/1.1 200") or "<html" not in page.stdout.lower():
            raise Failure(f"HMI page from the client namespace: {page.stdout[:300]!r} {page.stderr[-300:]}")
        ws = websocket_first_message(topology.ns("client"), gateway_address, port, operator_token)
        lines = ws.stdout.splitlines()
        if len(lines) < 3 or " 101 " not in lines[0] or lines[1] != "1" or json.loads(lines[2]).get("op") != "serverInfo":
            raise Failure(f"Foxglove WebSocket from the client namespace: {ws.stdout[:400]!r} {ws.stderr[-300:]}")
        print(f"2. HMI page (HTTPS 200) and Foxglove WebSocket over TLS (101, serverInfo) on {gateway_address}:{port} "
              "from the client namespace")

        # 3. A program runs. Realtime pacing on a shared machine: a deadline miss (a stalled
        #    machine) stops the cell; then the reset and the program are tried again, at most 3 times.
        program = os.path.join(volumes_dir, "cdpr-run", "compose-check.ngc")
        with open(program, "w") as f:
            f.write(SHORT_PROGRAM)
        common = ["--cell", "/etc/cdpr/cell.textproto", "--domain", "0", "--partition", CELL]
        attempts = []
        for attempt in range(1, 4):
            result = reset()
            if result.returncode != 0:
                attempts.append(f"reset: {result.stdout.strip()} {result.stderr.strip()}")
                time.sleep(1)
                continue
            outcome = None
            for step in (["load", "/var/lib/cdpr/run/compose-check.ngc"], ["start"]):
                result = exec_in("trajectory", ["cdpr", "motion"] + step + common)
                if result.returncode != 0:
                    outcome = f"{step[0]}: {result.stdout.strip()} {result.stderr.strip()}"
                    break
            if outcome is None:
                result = exec_in("trajectory", ["cdpr", "motion", "wait", "--timeout", "60"] + common, timeout=90)
                if result.returncode == 0:
                    break
                outcome = f"wait: {result.stdout.strip()} {result.stderr.strip()}"
            attempts.append(outcome)
            print(f"   attempt {attempt}: {outcome} (safety: {safety_status().get('causes')})")
        else:
            raise Failure("the program did not complete in 3 attempts:\n  " + "\n  ".join(attempts))
        print(f"3. program compose-check.ngc loaded, started and completed (attempt {len(attempts) + 1}): "
              + result.stdout.strip().splitlines()[-1])

        # 4. Kill the control container: restarted per its policy, the cell latched until a reset.
        control = containers["control"]
        containers["control"].kill(signal.SIGKILL)
        deadline = time.monotonic() + 10
        while control.restarts == 0 and time.monotonic() < deadline:
            time.sleep(0.1)
        if control.restarts != 1:
            raise Failure(f"control was not restarted after SIGKILL (policy {control.policy}, exits {control.exits})")
        wait_healthy("after the control restart", 60)
        time.sleep(2)
        latched = safety_status()
        if latched.get("state") == "NORMAL" or not latched.get("latched"):
            raise Failure(f"the cell is not latched after the control restart: {latched}")
        time.sleep(3)
        still = safety_status()
        if still.get("state") == "NORMAL":
            raise Failure(f"the latch cleared without a reset: {still}")
        result = reset()
        deadline = time.monotonic() + 15
        state = safety_status()
        while state.get("state") != "NORMAL" and time.monotonic() < deadline:
            time.sleep(0.5)
            state = safety_status()
        if state.get("state") != "NORMAL":
            raise Failure(f"not NORMAL after the reset ({result.stdout.strip()}): {state}")
        causes = [c.get("code") for c in latched.get("causes", [])]
        print(f"4. control killed -> restarted once ({control.policy}), healthy; cell {latched.get('state')} "
              f"latched (causes {causes}) until the reset, then NORMAL")

        # 5. The drives' side is never restarted automatically.
        sim = containers["sim"]
        sim.kill(signal.SIGKILL)
        time.sleep(3)
        if sim.restarts != 0 or sim.running():
            raise Failure(f"sim was restarted (policy {sim.policy}, restarts {sim.restarts})")
        print(f"5. sim killed -> not restarted (restart: {sim.policy})")

        recordings = os.listdir(os.path.join(volumes_dir, "cdpr-recordings"))
        if not any(r.endswith(".mcap") for r in recordings):
            raise Failure(f"no MCAP recording in the recorder's volume: {recordings}")
        print(f"recordings in the cdpr-recordings volume: {sorted(recordings)}")
        print("PASS: deploy/compose.yaml runs in network namespaces: health, HMI + WebSocket across namespaces, "
              "a program, restart policies and the safety latch")
        return 0
    except Failure as error:
        print(f"FAIL: {error}")
        for log in sorted(os.listdir(work)):
            if log.endswith(".log"):
                with open(os.path.join(work, log), errors="replace") as f:
                    tail = f.readlines()[-8:]
                print(f"--- {log}\n" + "".join(tail))
        return 1
    finally:
        stop_supervisor.set()
        for container in containers.values():
            container.stop()
        topology.teardown()
        if os.environ.get("CDPR_NETNS_KEEP") != "1":
            shutil.rmtree(work, ignore_errors=True)
        else:
            print(f"files kept in {work}")


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Failure as error:
        print(f"FAIL: {error}")
        sys.exit(1)
