#!/usr/bin/env bash
# Installs every Debian package the build, the tests and the HMI need.
# Idempotent and quiet: when everything is present it returns in well under a second.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev
  libprotobuf-dev protobuf-compiler
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  cyclonedds-dev cyclonedds-tools
  libboost-dev libssl-dev
  libsystemd-dev dpkg-dev
  libpng-dev libzstd-dev liblz4-dev
  openssl iproute2 procps
  clang libclang-rt-14-dev
)
if [[ "${CDPR_WITH_BROWSER:-1}" == "1" ]]; then
  packages+=(chromium)
fi
# The deploy tests (tests/deploy): docker-compose (v1, Python) only for `docker-compose config`
# (no Docker daemon needed; its recommended docker.io is not installed) and systemd for
# `systemd-analyze verify` of the units. The image (deploy/Dockerfile) skips both.
if [[ "${CDPR_WITH_COMPOSE:-1}" == "1" ]]; then
  packages+=(docker-compose systemd)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]})); then
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "install-deps: installing nodejs and npm"
  sudo_cmd=()
  if [[ $(id -u) -ne 0 ]]; then sudo_cmd=(sudo); fi
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi

# The HMI's toolchain (Vite 6, Vitest 3) runs on Node.js 18 (Debian bookworm's nodejs), 20 and 22+.
node_version=$(node -p 'process.versions.node')
if (( ${node_version%%.*} < 18 )); then
  echo "install-deps: Node.js $node_version is too old to build the HMI: it needs Node.js 18 or newer" >&2
  echo "  (Debian bookworm: 'apt-get install nodejs npm' gives 18.x; or put a newer node first on PATH)" >&2
  exit 1
fi
