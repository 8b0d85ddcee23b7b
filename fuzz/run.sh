#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 10 million) from its corpus, one after
# the other, and prints each target's executions, time and corpus size. Needs the nightly
# toolchain and cargo-fuzz (`cargo install cargo-fuzz`). Parsers are safe Rust, so the
# targets are built without AddressSanitizer (`-s none`), which runs them several times faster;
# a panic, an abort, a timeout (10 s) or an allocation past libFuzzer's RSS limit is a crash.
# FUZZ_BUILD_FLAGS adds cargo-fuzz build flags: `-a` keeps debug assertions and overflow
# checks in the optimized build (an arithmetic overflow is then a crash too).
# FUZZ_MALLOC_LIMIT_MB (default 2048) makes a single allocation larger than it a crash: with
# 256, the memory limit the readers are given, any allocation past volray's own checks shows.
# Usage: fuzz/run.sh [RUNS] [TARGET...]
set -euo pipefail
cd "$(dirname "$0")"
runs=${1:-10000000}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(colormap nrrd nifti raw nanovdb metaimage vtk_legacy vti npy dicom obj ply expression scene)
[ -d corpus ] || python3 seeds.py
cargo +nightly fuzz build -O -s none ${FUZZ_BUILD_FLAGS:-}
mkdir -p logs artifacts
for t in "${targets[@]}"; do
  start=$(date +%s)
  status=ok
  ./target/x86_64-unknown-linux-gnu/release/"$t" corpus/"$t" -runs="$runs" -timeout=10 \
    -rss_limit_mb=2048 -malloc_limit_mb="${FUZZ_MALLOC_LIMIT_MB:-2048}" -print_final_stats=1 -artifact_prefix=artifacts/"$t"- \
    >logs/"$t".log 2>&1 || status=crash
  secs=$(( $(date +%s) - start ))
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' logs/"$t".log | grep -o '[0-9]*$' || echo '?')
  files=$(ls corpus/"$t" | wc -l)
  bytes=$(du -sb corpus/"$t" | cut -f1)
  echo "$t: $status, $execs executions in $secs s, corpus $files files / $bytes bytes"
done
