#!/usr/bin/env bash
# Compares the one-thread CPU time of two softgpu binaries on one bench scene, run at the same
# time, one per core (swapped every run), so that the machine's drifts hit both alike.
# usage: scripts/pair-cpu.sh SCENE RUNS BINARY_A BINARY_B   (prints the ratios B/A and their median)
set -euo pipefail
scene=$1; runs=$2; a=$3; b=$4
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
one() { # core binary file
    { SOFTGPU_OSMESA=/nonexistent /usr/bin/time -f %U taskset -c "$1" "$2" bench --threads 1 --scenes "$scene" \
        --frames 30 --warmup 3 >/dev/null; } 2>"$3"
}
for i in $(seq "$runs"); do
    if [ $((i % 2)) = 1 ]; then ca=0 cb=1; else ca=1 cb=0; fi
    one "$ca" "$a" "$out/a" &
    one "$cb" "$b" "$out/b"
    wait
    echo "$(tail -1 "$out/a") $(tail -1 "$out/b")"
done | python3 -c "
import sys, statistics
pairs = [tuple(map(float, line.split())) for line in sys.stdin]
ratios = [b / a for a, b in pairs]
print('$scene B/A', ' '.join(f'{r:.3f}' for r in ratios), f'median {statistics.median(ratios):.3f}')"
