#!/usr/bin/env bash
# Runs the G-code fuzz target under libFuzzer when the main build uses another compiler (GCC):
# configures a second, clang-built tree of the project (the libraries instrumented for coverage
# with -fsanitize=fuzzer-no-link,address), builds only fuzz_gcode there and runs it for SECONDS on
# a scratch copy of the checked-in corpus. New crashing inputs are left in the scratch directory.
# Usage: run_libfuzzer.sh SOURCE_DIR BINARY_DIR SECONDS
set -euo pipefail
source_dir=$1
binary_dir=$2
seconds=$3
tree="$binary_dir/clang"
scratch="$binary_dir/corpus_scratch"
mkdir -p "$scratch" "$binary_dir/artifacts"
if [[ ! -f "$tree/build.ninja" ]]; then
  # -O1 with line tables: what AddressSanitizer recommends, and file:line in a crash's stack.
  cmake -S "$source_dir" -B "$tree" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only" \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined" \
    -DBUILD_TESTING=ON -DCDPR_WERROR=OFF -DCDPR_ASSERTIONS=ON >"$binary_dir/clang-configure.log" 2>&1 ||
    { tail -30 "$binary_dir/clang-configure.log"; exit 1; }
fi
cmake --build "$tree" --target fuzz_gcode -j"$(nproc)" >"$binary_dir/clang-build.log" 2>&1 ||
  { tail -40 "$binary_dir/clang-build.log"; exit 1; }
ASAN_OPTIONS=detect_leaks=0 UBSAN_OPTIONS=halt_on_error=1 \
  "$tree/tests/fuzz/fuzz_gcode" -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -artifact_prefix="$binary_dir/artifacts/" -print_final_stats=1 "$scratch" "$source_dir/tests/fuzz/corpus/gcode"
