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
  libpng-dev
  openssl iproute2 procps
  clang libclang-rt-14-dev
)
if [[ "${CDPR_WITH_BROWSER:-1}" == "1" ]]; then
  packages+=(chromium)
fi
# docker-compose (v1, Python): only `docker-compose config` for tests/deploy (no Docker daemon
# needed; its recommended docker.io is not installed). The image (deploy/Dockerfile) skips it.
if [[ "${CDPR_WITH_COMPOSE:-1}" == "1" ]]; then
  packages+=(docker-compose)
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
