# The image of every service of the cell (deploy/compose.yaml runs one container per process).
#   docker build -f deploy/Dockerfile -t cdpr:latest .        (from the repository root)
#
# Stage "build": Debian bookworm with the build dependencies of deploy/install-deps.sh (without the
# browser of the HMI tests and docker-compose), a Release build without tests or benchmarks, then
# `cmake --install` into /opt/cdpr (bin/, share/cdpr/{cells,cyclonedds,programs,security,hmi}).
# Stage "runtime": bookworm-slim with only the shared libraries the executables link (the Depends
# that dpkg-shlibdeps finds for the Debian package, docs/install.md; deploy.deb checks that this
# list covers them) and the installed tree: no compiler, no headers, no sources.
FROM debian:bookworm AS build

ENV DEBIAN_FRONTEND=noninteractive \
    CDPR_WITH_BROWSER=0 \
    CDPR_WITH_COMPOSE=0

WORKDIR /src
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN apt-get update -qq && deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*

COPY . .
RUN CDPR_BUILD_DIR=/build deploy/build -DBUILD_TESTING=OFF -DCDPR_BUILD_BENCHMARKS=OFF \
 && cmake --install /build --prefix /opt/cdpr

FROM debian:bookworm-slim AS runtime

ENV DEBIAN_FRONTEND=noninteractive \
    PATH=/opt/cdpr/bin:$PATH
RUN apt-get update -qq \
 && apt-get install -y -qq --no-install-recommends \
      libddsc0debian libprotobuf32 libspdlog1.10 libfmt9 libsystemd0 libstdc++6 \
      libssl3 libzstd1 liblz4-1 libpng16-16 \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /etc/cdpr /var/lib/cdpr/run
COPY --from=build /opt/cdpr /opt/cdpr

WORKDIR /var/lib/cdpr/run
# Every container runs one service; the command comes from deploy/compose.yaml.
CMD ["cdpr-launch", "--help"]
