# DDS Security for deploy/compose.yaml (deploy/security): each container joins with its own identity.
#   CDPR_SECURITY_DIR=/etc/cdpr/security CDPR_SECURITY_NETWORK_XML=/etc/cdpr/cyclonedds/compose.xml \
#     deploy/security/make-certs.sh deploy/security-out
#   CELL=romp docker compose -f deploy/compose.yaml -f deploy/compose.security.yaml up
# The Cyclone sections of make-certs.sh name their files under CDPR_SECURITY_DIR, where the folder
# is mounted read-only. The health checks run in the same containers with the same identity.
x-security-volume: &security-volume "${CDPR_SECURITY_OUT:-./security-out}:/etc/cdpr/security:ro"

services:
  sim:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/sim.xml
    volumes:
      - *security-volume
  safety:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/safety.xml
    volumes:
      - *security-volume
  estimation:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/estimation.xml
    volumes:
      - *security-volume
  control:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/control.xml
    volumes:
      - *security-volume
  trajectory:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/trajectory.xml
    volumes:
      - *security-volume
  recorder:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/recorder.xml
    volumes:
      - *security-volume
  gateway:
    environment:
      CYCLONEDDS_URI: file:///etc/cdpr/cyclonedds/compose.xml,file:///etc/cdpr/security/gateway.xml
    volumes:
      - *security-volume
