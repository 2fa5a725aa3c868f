#!/usr/bin/env bash
# A new user's first start:
#  - `deploy/run --help` answers at once on a tree that was never built (no build is started: the
#    build directory is not even created), with the launcher's own help text (deploy/run.help, kept
#    equal to `cdpr-launch --help` here);
#  - a product-only configuration (what deploy/run builds: the CMake defaults) has no test and no
#    benchmark target, and has the product's executables.
# Usage: first_start_test.sh SOURCE_DIR WORK_DIR CDPR_LAUNCH
set -euo pipefail
source=$1
work=$2/first-start-$$
launcher=$3
rm -rf "$work"
mkdir -p "$work"
trap 'rm -rf "$work"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# 1. --help before any build (the best of three calls: a stall of a loaded machine may hit one).
elapsed_ms=999999
for attempt in 1 2 3; do
  start=$(date +%s%N)
  CDPR_BUILD_DIR="$work/never-built" "$source/deploy/run" --help >"$work/help.txt" 2>"$work/help.err" || fail "deploy/run --help exited $?"
  ms=$((($(date +%s%N) - start) / 1000000))
  ((ms < elapsed_ms)) && elapsed_ms=$ms
done
echo "deploy/run --help on a never-built tree: ${elapsed_ms} ms (best of 3)"
((elapsed_ms < 1000)) || fail "deploy/run --help took ${elapsed_ms} ms (expected within a second)"
[[ ! -e "$work/never-built" ]] || fail "deploy/run --help created the build directory (it started a build)"
grep -q -- "--program" "$work/help.txt" || fail "the help text does not list --program"
[[ ! -s "$work/help.err" ]] || fail "deploy/run --help wrote to stderr: $(head -3 "$work/help.err")"

# 2. The checked-in text is the launcher's.
"$launcher" --help >"$work/launcher-help.txt"
if ! diff -u "$source/deploy/run.help" "$work/launcher-help.txt" >"$work/help.diff"; then
  fail "deploy/run.help differs from cdpr-launch --help (regenerate: cdpr-launch --help > deploy/run.help)"
  head -40 "$work/help.diff"
fi

# 3. The product configuration builds no test and no benchmark.
if ! cmake -S "$source" -B "$work/product" -G Ninja >"$work/configure.log" 2>&1; then
  fail "the product configuration failed"
  tail -20 "$work/configure.log"
else
  ninja -C "$work/product" -t targets all | cut -d: -f1 >"$work/targets.txt"
  test_targets=$(grep -E '(^|/)(unit_[a-z_]+|[a-z_]*tests?|[a-z_]*_bench|gtest[a-z_]*|gmock[a-z_]*|benchmark[a-z_]*)$' "$work/targets.txt" \
    | grep -vE '(^|/)(test|CMakeFiles)$' || true)
  if [[ -n "$test_targets" ]]; then
    fail "the product configuration has test or benchmark targets:"
    echo "$test_targets" | head -20
  fi
  for executable in cdpr-sim cdpr-control cdpr-trajectory cdpr-estimation cdpr-safety cdpr-launch cdpr cdpr-gateway; do
    grep -qE "(^|/)$executable\$" "$work/targets.txt" || fail "the product configuration lacks $executable"
  done
  echo "product configuration: $(grep -cE '\.o$' "$work/targets.txt") objects, no test or benchmark target"
fi
if ((failures > 0)); then
  echo "first start: $failures failure(s)"
  exit 1
fi
echo "PASS"
