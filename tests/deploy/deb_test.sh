#!/usr/bin/env bash
# deploy.deb: the Debian package of the build tree (cpack -G DEB on the already built binaries),
# inspected and installed into a temporary root as dpkg does it:
#   1. cdpr_<version>_amd64.deb exists; `dpkg-deb -I`: Depends from dpkg-shlibdeps (Cyclone DDS,
#      protobuf, spdlog, fmt, libsystemd, libstdc++), the maintainer scripts; `dpkg-deb -c`: the
#      executables in /usr/bin, the units in /usr/lib/systemd/system, share/cdpr, the CMake package;
#      the runtime stage of deploy/Dockerfile installs each library package of those Depends;
#   2. `dpkg --root ROOT --force-script-chrootless` installs it (postinst runs with DPKG_ROOT=ROOT):
#      the cdpr system user in ROOT/etc/passwd, ROOT/etc/cdpr/{cell.textproto,gateway.tokens,cdpr.env},
#      ROOT/var/lib/cdpr/run owned by cdpr;
#   3. ROOT/usr/bin/cdpr --version and a lockstep program with ROOT/usr/bin/cdpr-launch;
#   4. the units under ROOT pass systemd_units_test.py (plan equality + systemd-analyze --root verify);
#   5. `dpkg --root ROOT --purge cdpr` removes ROOT/etc/cdpr and ROOT/var/lib/cdpr.
# Usage: deb_test.sh BUILD_DIR SOURCE_DIR VERSION        Exit: 0 pass, 1 fail.
set -uo pipefail
build=$1 source=$2 version=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/cdpr-deb.XXXXXX")
trap 'rm -rf "$work"' EXIT

# 1. Package the build tree's binaries as they are. `cpack -G DEB` in a build tree first builds
#    every target (the whole test configuration here); running the tree's install script instead
#    (CPACK_INSTALL_SCRIPTS, prefix /usr under cpack's DESTDIR) packages exactly what is built.
cat >"$work/install.cmake" <<EOF
set(CMAKE_INSTALL_PREFIX /usr)
include("$build/cmake_install.cmake")
EOF
if ! cpack --config "$build/CPackConfig.cmake" -G DEB -B "$work/out" -D CPACK_INSTALL_CMAKE_PROJECTS= \
    -D CPACK_INSTALL_SCRIPTS="$work/install.cmake" >"$work/cpack.log" 2>&1; then
  tail -30 "$work/cpack.log"
  fail "cpack -G DEB"
fi
deb="$work/out/cdpr_${version}_amd64.deb"
[[ -f "$deb" ]] || { ls "$work/out"; fail "no $(basename "$deb")"; }
echo "package: $(basename "$deb"), $(( $(stat -c %s "$deb") / 1024 )) KiB"

info=$(dpkg-deb -I "$deb") || fail "dpkg-deb -I"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for dependency in libddsc0debian libprotobuf libspdlog libfmt libsystemd0 libstdc++6 libc6 adduser; do
  [[ "$depends" == *"$dependency"* ]] || fail "Depends lacks $dependency (dpkg-shlibdeps): $depends"
done
# 1b. The container image's runtime stage (deploy/Dockerfile, which cannot be built without a Docker
#     daemon) installs every library package the executables need: each Depends of the package
#     (dpkg-shlibdeps) is in its apt-get install list, or provided by one in it (libspdlog1.10
#     provides libspdlog1.10-fmt9), or essential in bookworm-slim; adduser, passwd and openssl serve
#     the maintainer scripts, which the image does not run.
#     The list: the lines after the runtime stage's `apt-get install`, up to the next `&&`.
runtime_packages=$(awk '/^FROM .* AS runtime/ { runtime = 1 } runtime && /apt-get install/ { list = 1; next }
    list && /^ *&&/ { list = 0 } list' "$source/deploy/Dockerfile" | tr -d '\\' | tr ' ' '\n' |
  grep -E '^[a-z0-9][a-z0-9.+-]+$' | sort -u)
[[ -n "$runtime_packages" ]] || fail "no apt-get install list in the runtime stage of deploy/Dockerfile"
provided=$(for package in $runtime_packages; do dpkg-query -W -f '${Provides}\n' "$package" 2>/dev/null; done |
  tr ',' '\n' | sed 's/ *(.*//; s/^ *//')
for dependency in $(echo "$depends" | tr ',' '\n' | sed 's/|.*//; s/(.*//; s/ //g'); do
  case "$dependency" in adduser | passwd | openssl | libc6 | libgcc-s1) continue ;; esac
  grep -qx "$dependency" <<<"$runtime_packages" || grep -qx "$dependency" <<<"$provided" ||
    fail "deploy/Dockerfile's runtime stage does not install $dependency (a Depends of the package: $depends)"
done
echo "deploy/Dockerfile runtime stage installs every library of Depends: $(echo $runtime_packages)"
[[ "$(dpkg-deb -f "$deb" Package)" == cdpr ]] || fail "Package is not cdpr"
[[ "$(dpkg-deb -f "$deb" Architecture)" == amd64 ]] || fail "Architecture is not amd64"
for script in postinst prerm postrm; do
  echo "$info" | grep -qE "^ +[0-9]+ bytes, +[0-9]+ lines +\*? *$script " || fail "maintainer script $script missing:\n$info"
done

contents=$(dpkg-deb -c "$deb") || fail "dpkg-deb -c"
for file in ./usr/bin/cdpr ./usr/bin/cdpr-launch ./usr/bin/cdpr-sim ./usr/bin/cdpr-safety ./usr/bin/cdpr-estimation \
    ./usr/bin/cdpr-control ./usr/bin/cdpr-trajectory ./usr/bin/cdpr-recorder ./usr/bin/cdpr-gateway \
    ./usr/lib/systemd/system/cdpr.target ./usr/lib/systemd/system/cdpr-sim.service \
    ./usr/share/cdpr/cells/romp.textproto ./usr/share/cdpr/cyclonedds/local.xml \
    ./usr/share/cdpr/programs/romp-test-trajectory.ngc ./usr/share/cdpr/security/governance.xml \
    ./usr/lib/cmake/cdpr/cdprConfig.cmake; do
  echo "$contents" | grep -q " $file\$" || fail "$file not in the package"
done
if [[ -f "$build/hmi/dist/index.html" ]]; then
  echo "$contents" | grep -q " ./usr/share/cdpr/hmi/index.html$" || fail "the HMI is not in the package"
fi
if echo "$contents" | grep -q " ./etc/\| ./var/"; then
  fail "the package ships files in /etc or /var (postinst creates them)"
fi

# 2. Install into a temporary root: dpkg's own database there, the scripts run with DPKG_ROOT.
root="$work/root"
mkdir -p "$root/var/lib/dpkg/info" "$root/var/lib/dpkg/updates" "$root/etc"
: >"$root/var/lib/dpkg/status"
: >"$root/var/lib/dpkg/available"
printf 'root:x:0:0:root:/root:/bin/bash\n' >"$root/etc/passwd"
printf 'root:x:0:\n' >"$root/etc/group"
printf 'root:*:19000:0:99999:7:::\n' >"$root/etc/shadow"
printf 'root:*::\n' >"$root/etc/gshadow"
if ! dpkg --root="$root" --force-script-chrootless --force-depends --log=/dev/null -i "$deb" >"$work/dpkg.log" 2>&1; then
  cat "$work/dpkg.log"
  fail "dpkg --root -i"
fi
grep -q '^cdpr:x:[0-9]*:[0-9]*:' "$root/etc/passwd" || fail "postinst did not create the cdpr user"
uid=$(awk -F: '$1 == "cdpr" { print $3 }' "$root/etc/passwd")
[[ "$uid" -lt 1000 ]] || fail "cdpr is not a system user (uid $uid)"
cmp -s "$root/etc/cdpr/cell.textproto" "$source/deploy/cells/romp.textproto" || fail "/etc/cdpr/cell.textproto is not the ROMP cell"
[[ "$(stat -c %a "$root/etc/cdpr/gateway.tokens")" == 600 ]] || fail "gateway.tokens is not mode 0600 (the gateway refuses a token file others can read)"
[[ "$(stat -c %u "$root/etc/cdpr/gateway.tokens")" == "$uid" ]] || fail "gateway.tokens is not owned by cdpr (the gateway runs as cdpr)"
[[ -f "$root/etc/cdpr/tls/cert.pem" && "$(stat -c %a "$root/etc/cdpr/tls/key.pem")" == 600 ]] ||
  fail "no gateway TLS certificate /etc/cdpr/tls/cert.pem with a 0600 key"
openssl x509 -in "$root/etc/cdpr/tls/cert.pem" -noout -checkend 86400 >/dev/null || fail "the gateway TLS certificate does not parse or expires within a day"
grep -q '^CDPR_GATEWAY_TLS_CERT=/etc/cdpr/tls/cert.pem$' "$root/etc/cdpr/cdpr.env" || fail "cdpr.env does not give the gateway its TLS certificate"
[[ $(grep -cE '^(operator|maintainer|viewer) [a-z]+ [0-9a-f]{48}$' "$root/etc/cdpr/gateway.tokens") -eq 3 ]] ||
  fail "gateway.tokens has not three random tokens"
[[ -f "$root/etc/cdpr/cdpr.env" ]] || fail "no /etc/cdpr/cdpr.env"
[[ "$(stat -c %u "$root/var/lib/cdpr/run")" == "$uid" ]] || fail "/var/lib/cdpr/run is not owned by cdpr"
[[ -d "$root/var/lib/cdpr/run/recordings" ]] || fail "no /var/lib/cdpr/run/recordings"
echo "installed into $root: user cdpr (uid $uid), /etc/cdpr, /var/lib/cdpr"

# 3. The installed programs, from the root (no build tree on PATH).
clean_env() { env -i HOME="${HOME:-/root}" PATH=/usr/sbin:/usr/bin:/sbin:/bin "$@"; }
version_line=$(clean_env "$root/usr/bin/cdpr" --version) || fail "cdpr --version"
[[ "$version_line" == "cdpr $version" ]] || fail "cdpr --version: '$version_line', expected 'cdpr $version'"
echo "$version_line"
bash "$source/tests/deploy/install_test.sh" lockstep "$root/usr" || fail "lockstep program from the package root"

# 4. The packaged units, with systemd's own units beside them (sysinit.target ... as on a cell PC).
cp -an /usr/lib/systemd/system/. "$root/usr/lib/systemd/system/" 2>/dev/null ||
  fail "cannot copy the host's systemd units into the root"
python3 "$source/tests/deploy/systemd_units_test.py" --prefix /usr --root "$root" || fail "systemd units of the package"

# 5. Purge.
dpkg --root="$root" --force-script-chrootless --force-depends --log=/dev/null --purge cdpr >"$work/purge.log" 2>&1 ||
  { cat "$work/purge.log"; fail "dpkg --purge"; }
[[ ! -e "$root/etc/cdpr" && ! -e "$root/var/lib/cdpr" && ! -e "$root/usr/bin/cdpr" &&
   ! -e "$root/usr/lib/systemd/system/cdpr.target" ]] || fail "purge left files"
echo "PASS: $(basename "$deb") built from the build tree, inspected, installed into a root, run and purged"
