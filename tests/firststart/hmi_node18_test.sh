#!/usr/bin/env bash
# The HMI builds with the Node.js a plain Debian bookworm machine gets from deploy/install-deps.sh:
# Debian's own nodejs 18 (apt-get install nodejs). The packages (nodejs, libnode108 and the
# JavaScript modules its built-ins load from /usr/share/nodejs) are fetched with `apt-get download`
# from Debian's archive and unpacked into a scratch root; a private mount namespace puts their
# /usr/share/nodejs in place, so the machine's own Node.js is left alone. Then the type check and
# `vite build` of hmi/ run with that node and the output is checked.
# Usage: hmi_node18_test.sh SOURCE_DIR WORK_DIR
set -euo pipefail
source=$1
work=$2/node18-$$
rm -rf "$work"
mkdir -p "$work/debs" "$work/root"
trap 'rm -rf "$work"' EXIT

if [[ ! -d "$source/hmi/node_modules" ]]; then
  echo "FAIL: $source/hmi/node_modules is missing (deploy/build runs npm ci)"
  exit 1
fi

# Debian's nodejs 18, whatever else provides "nodejs" on this machine (e.g. a newer build).
version=$(apt-cache madison nodejs | awk -F'|' '{gsub(/ /, "", $2); print $2}' | grep -E '^18\.' | head -1 || true)
if [[ -z "$version" ]]; then
  apt-get update -qq >/dev/null 2>&1 || true
  version=$(apt-cache madison nodejs | awk -F'|' '{gsub(/ /, "", $2); print $2}' | grep -E '^18\.' | head -1 || true)
fi
if [[ -z "$version" ]]; then
  echo "FAIL: no Debian nodejs 18.x in the package lists (apt-cache madison nodejs)"
  exit 1
fi
packages=("nodejs=$version" "libnode108=$version")
for dependency in $(apt-cache depends "libnode108=$version" | awk '/Depends: node-/ {print $2}'); do
  packages+=("$dependency")
done
# Shared libraries libnode108 needs that this machine may lack.
for library in libuv1 libc-ares2 libicu72 libnghttp2-14 libbrotli1; do
  dpkg-query -W -f='${Status}' "$library" 2>/dev/null | grep -q "install ok installed" || packages+=("$library")
done
(cd "$work/debs" && apt-get download -qq "${packages[@]}" 2>/dev/null) || {
  echo "FAIL: apt-get download ${packages[*]} failed"
  exit 1
}
for deb in "$work"/debs/*.deb; do dpkg-deb -x "$deb" "$work/root"; done
libs="$work/root/usr/lib/x86_64-linux-gnu"
node="$work/root/usr/bin/node"

cat >"$work/build.sh" <<SCRIPT
set -euo pipefail
mkdir -p /usr/share/nodejs
mount --bind "$work/root/usr/share/nodejs" /usr/share/nodejs
export LD_LIBRARY_PATH="$libs"
echo "node \$("$node" --version) (Debian $version)"
cd "$source/hmi"
"$node" node_modules/typescript/bin/tsc --noEmit -p tsconfig.json
"$node" node_modules/vite/bin/vite.js build --outDir "$work/dist" --emptyOutDir --logLevel warn
SCRIPT
if ! unshare --mount bash "$work/build.sh"; then
  echo "FAIL: the HMI does not build with Debian's node $version"
  exit 1
fi
[[ -f "$work/dist/index.html" ]] || { echo "FAIL: no index.html in the build output"; exit 1; }
ls "$work"/dist/assets/*.js >/dev/null 2>&1 || { echo "FAIL: no JavaScript bundle in the build output"; exit 1; }
grep -q '<script type="module"' "$work/dist/index.html" || { echo "FAIL: index.html does not load the bundle"; exit 1; }
echo "PASS: the HMI builds with Debian's node $version ($(du -sh "$work/dist" | cut -f1))"
