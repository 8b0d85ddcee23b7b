"""The hottest blocks of one function, from a callgrind profile of one instruction per line.

    valgrind --tool=callgrind --dump-instr=yes --dump-line=no --callgrind-out-file=cg.out \
        target/release/volray render bench/mlobb-unshaded.toml --width 128 --height 128 \
        --threads 1 --output /tmp/u.png
    python3 bench/mca/hot_blocks.py cg.out target/release/volray 'Walk::packets_avx2'

Prints each instantiation of the function that ran, then its runs of consecutive instructions
with one execution count (basic blocks), most executed first: the address ranges to hand to
bench/mca/extract.sh, and how often each ran (per packet, per passing packet, ...).
"""

import collections
import subprocess
import sys


def instruction_counts(path):
    counts = collections.Counter()
    address, after_call = 0, False
    for line in open(path):
        if line.startswith("calls="):
            # The next cost line is the call's inclusive cost, not its own execution count.
            after_call = True
            continue
        if not line or line[0] not in "0123456789+-*":
            continue
        parts = line.split()
        pos = parts[0]
        number = lambda s: int(s, 16) if s.startswith("0x") else int(s)
        if pos.startswith("0x"):
            address = int(pos, 16)
        elif pos[0] == "+":
            address += number(pos[1:])
        elif pos[0] == "-":
            address -= number(pos[1:])
        elif pos != "*":
            address = int(pos)
        if after_call:
            after_call = False
        elif len(parts) > 1:
            counts[address] += int(parts[1])
    return counts


def main():
    profile, binary, name = sys.argv[1:4]
    counts = instruction_counts(profile)
    symbols = subprocess.run(["nm", "-C", "-S", binary], capture_output=True, text=True)
    for line in symbols.stdout.splitlines():
        fields = line.split(" ", 3)
        if len(fields) < 4 or name not in fields[3]:
            continue
        lo = int(fields[0], 16)
        hi = lo + int(fields[1], 16)
        inside = sorted((a, c) for a, c in counts.items() if lo <= a < hi)
        if not inside:
            continue
        blocks = []
        for a, c in inside:
            if blocks and blocks[-1][2] == c and a - blocks[-1][1] < 16:
                blocks[-1][1] = a
            else:
                blocks.append([a, a, c])
        print(f"{fields[3]} at {lo:#x}: {sum(c for _, c in inside)} instructions executed")
        for start, end, count in sorted(blocks, key=lambda b: -b[2])[:25]:
            print(f"  {start:#x} {end:#x} {count}")


if __name__ == "__main__":
    main()
