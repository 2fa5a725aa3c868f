# One container per process of a cell. Same binaries, same command lines as deploy/run: the
# commands below are checked against
#   cdpr-launch $CELL --print-plan --json --container-paths --run-dir /var/lib/cdpr/run
#               --tokens /run/secrets/gateway_tokens --domain 0 --require-reset --record --bind 0.0.0.0
# by tests/deploy/compose_test.py (ctest deploy.compose_plan*), and the topology is run as it is
# here, one network namespace per service, by tests/deploy/compose_netns_test.py (deploy.compose_netns).
# Change the launcher's plan (services/launcher/src/service_plan.cpp) and this file together.
#
#   CELL=romp docker compose -f deploy/compose.yaml up --build      (CELL = romp | rowc, default romp)
#   HMI: https://localhost:8765/  (TLS: the gateway_tls_* secrets below; operator tokens: the secret
#   file below, "role name token" lines, mode 0600)
#
# The image (deploy/Dockerfile) holds the `cmake --install` tree in /opt/cdpr. The gateway listens
# on every interface of its container (--bind 0.0.0.0, published port 8765), so its token file is
# mandatory: cdpr-gateway refuses to start off loopback without tokens.
#
# DDS: Cyclone DDS with unicast peers named after the services (deploy/cyclonedds/compose.xml,
# Docker's DNS resolves them), partition = the cell name, domain 0.
#
# Restart policies and the safety latch:
#  - cdpr-safety runs with --require-reset (no --auto-reset-at-start): whenever it (re)starts it
#    comes up STOPPED and latched, and only an operator RESET from the HMI releases the drives. So
#    restarting a crashed service never resumes motion by itself: the drives stopped on their own
#    (DriveCommand / SafetyState deadlines), safety latched the lost service, and the latch stays
#    until a person has looked and reset.
#  - sim (the drives) is never restarted automatically ("no"): a restarted drive bridge is a new
#    plant state (encoders re-homed); a person must check the cell and start it again.
#  - the other services restart on failure, at most 3 times (a configuration error, exit 3, would
#    otherwise loop forever); a restart while latched is harmless and saves a manual start.
#  - stop_grace_period lets each service finish its lifecycle (STOPPING -> FINISHED) on SIGTERM.
#
# Health: each container is healthy while its service publishes ServiceStatus READY or ACTIVE
# (`cdpr service-status NAME`).
#
# Recordings: cdpr-recorder writes rotating MCAP files (4 GiB budget) into the volume
# cdpr-recordings, mounted at /var/lib/cdpr/run/recordings.

x-cdpr-service: &cdpr-service
  image: cdpr:latest
  build:
    context: ..
    dockerfile: deploy/Dockerfile
  init: true
  environment:
    CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml
  volumes:
    - ./cells/${CELL:-romp}.textproto:/etc/cdpr/cell.textproto:ro
    - ./cyclonedds/compose.xml:/etc/cdpr/cyclonedds/compose.xml:ro
    - cdpr-run:/var/lib/cdpr/run
  stop_grace_period: 10s
  restart: on-failure:3

x-health: &health
  interval: 5s
  timeout: 4s
  retries: 3
  start_period: 30s

services:
  sim:
    <<: *cdpr-service
    restart: "no"
    command: [cdpr-sim, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info, --mode, paced, --require-safety, --lockstep-follow, "setpoint,safety,payload"]
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, sim, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  safety:
    <<: *cdpr-service
    command: [cdpr-safety, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info, --services, "drives,control,trajectory,estimation,gateway", --heartbeat-cycles, "1"]
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, safety, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  estimation:
    <<: *cdpr-service
    command: [cdpr-estimation, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info]
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, estimation, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  control:
    <<: *cdpr-service
    command: [cdpr-control, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info]
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, control, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  trajectory:
    <<: *cdpr-service
    command: [cdpr-trajectory, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info, --parts-log, /var/lib/cdpr/run/parts.jsonl]
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, trajectory, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  recorder:
    <<: *cdpr-service
    command: [cdpr-recorder, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info, --out, /var/lib/cdpr/run/recordings, --max-file-mb, "256", --max-file-s, "600",
              --max-total-mb, "4096"]
    volumes:
      - ./cells/${CELL:-romp}.textproto:/etc/cdpr/cell.textproto:ro
      - ./cyclonedds/compose.xml:/etc/cdpr/cyclonedds/compose.xml:ro
      - cdpr-run:/var/lib/cdpr/run
      - cdpr-recordings:/var/lib/cdpr/run/recordings
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, recorder, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

  gateway:
    <<: *cdpr-service
    command: [cdpr-gateway, --cell, /etc/cdpr/cell.textproto, --domain, "0", --partition, "${CELL:-romp}",
              --log-level, info, --bind, 0.0.0.0, --port, "8765", --hmi-dir, /opt/cdpr/share/cdpr/hmi,
              --calibration-out, /var/lib/cdpr/run/calibration.textproto,
              --audit-log, /var/lib/cdpr/run/audit.jsonl,
              --tokens, /run/secrets/gateway_tokens]
    # HTTPS/WSS on every interface of the container (the published port): the certificate and key
    # are secrets (deploy/security/make-certs.sh OUT_DIR writes gateway-tls/{cert,key}.pem).
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml
      CDPR_GATEWAY_BIND: 0.0.0.0
      CDPR_GATEWAY_TLS_CERT: /run/secrets/gateway_tls_cert
      CDPR_GATEWAY_TLS_KEY: /run/secrets/gateway_tls_key
    ports:
      - "${CDPR_GATEWAY_PORT:-8765}:8765"
    secrets:
      - gateway_tokens
      - gateway_tls_cert
      - gateway_tls_key
    healthcheck:
      <<: *health
      test: [CMD, cdpr, service-status, gateway, --domain, "0", --partition, "${CELL:-romp}", --timeout, "3"]

secrets:
  # "role name token" per line, e.g. `operator operator <random hex>` (as deploy/run writes them).
  gateway_tokens:
    file: ${CDPR_GATEWAY_TOKENS:-./secrets/gateway.tokens}
  # The gateway's TLS certificate chain and key (PEM), e.g. from deploy/security/make-certs.sh.
  gateway_tls_cert:
    file: ${CDPR_GATEWAY_TLS_CERT:-./security-out/gateway-tls/cert.pem}
  gateway_tls_key:
    file: ${CDPR_GATEWAY_TLS_KEY:-./security-out/gateway-tls/key.pem}

volumes:
  cdpr-run:
  cdpr-recordings:
