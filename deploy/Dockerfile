# One image with every service of the cell (deploy/compose.yaml runs one container per process).
#   docker build -f deploy/Dockerfile -t cdpr:latest .        (from the repository root)
# Debian bookworm, the dependencies of deploy/install-deps.sh (without the browser used by the HMI
# tests), a Release build, then only the executables, the cells, the Cyclone XMLs and the built HMI
# are kept under /opt/cdpr (the layout cdpr-launch and the runtime look up: bin/, share/cdpr/).
FROM debian:bookworm

ENV DEBIAN_FRONTEND=noninteractive \
    CDPR_WITH_BROWSER=0 \
    CDPR_WITH_COMPOSE=0 \
    PATH=/opt/cdpr/bin:$PATH

WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN apt-get update -qq && deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*

COPY . .
RUN CDPR_BUILD_DIR=/build deploy/build -DBUILD_TESTING=OFF \
 && mkdir -p /opt/cdpr/bin /opt/cdpr/share/cdpr \
 && find /build/services /build/gateway -maxdepth 3 -type f -perm -u+x \( -name 'cdpr-*' -o -name cdpr \) \
        ! -name '*-test*' -exec cp {} /opt/cdpr/bin/ \; \
 && cp -r deploy/cells deploy/cyclonedds deploy/programs deploy/security /opt/cdpr/share/cdpr/ \
 && if [ -f /build/hmi/dist/index.html ]; then cp -r /build/hmi/dist /opt/cdpr/share/cdpr/hmi; \
    elif [ -f hmi/dist/index.html ]; then cp -r hmi/dist /opt/cdpr/share/cdpr/hmi; fi \
 && mkdir -p /etc/cdpr /var/lib/cdpr/run \
 && cd / && rm -rf /build /src

WORKDIR /var/lib/cdpr/run
# Every container runs one service; the command comes from deploy/compose.yaml.
CMD ["cdpr-launch", "--help"]
