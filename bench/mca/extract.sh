#!/usr/bin/env bash
# The instructions of address ranges of a binary, as llvm-mca input (AT&T syntax, branches,
# calls and returns left out: llvm-mca models the straight line of one iteration).
#   bench/mca/extract.sh target/release/volray 0x4c11a7 0x4c13f8 > step.s
#   llvm-mca -mcpu=znver3 -iterations=100 step.s
#   llvm-mca -mcpu=sapphirerapids -iterations=100 step.s
# The ranges come from bench/mca/hot_blocks.py; the last address of a range is included.
set -euo pipefail
binary=$1
shift
while [ $# -ge 2 ]; do
  objdump -d --no-show-raw-insn --start-address="$1" \
    --stop-address="$(printf '0x%x' $(($2 + 1)))" "$binary" |
    grep -P '^\s+[0-9a-f]+:\t' | cut -f2- | sed -E 's/<[^>]*>//g' |
    grep -vE '^\s*(j[a-z]+|call|ret)\b' || true
  shift 2
done
