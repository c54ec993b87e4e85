#!/usr/bin/env bash
# Instructions one bench frame executes, by function: valgrind's callgrind on the AVX2 path (it
# cannot run AVX-512), the difference of a 9-frame and a 3-frame run divided by 6, so set-up is
# not counted. Exact and repeatable where timings on this VM are not (no PMU counters).
# Usage: scripts/frame-instructions.sh SCENE [BINARY] [ROWS]   e.g. scripts/frame-instructions.sh S4
set -euo pipefail
SCENE=${1:?usage: $0 SCENE [BINARY] [ROWS]}
BIN=${2:-target/release/softgpu}
ROWS=${3:-25}
command -v valgrind >/dev/null || { echo "needs valgrind (apt-get install valgrind)" >&2; exit 1; }
[ -x "$BIN" ] || { echo "no binary at $BIN (cargo build --release -p softgpu-cli)" >&2; exit 1; }
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
for FRAMES in 3 9; do
    # The bench runs each side in a child process; only the softgpu child's profile is read.
    SOFTGPU_OSMESA=/nonexistent SOFTGPU_SIMD=avx2 valgrind --tool=callgrind --trace-children=yes \
        --callgrind-out-file="$DIR/f$FRAMES.%p" "$BIN" bench --threads 1 --scenes "$SCENE" \
        --frames "$FRAMES" --warmup 0 >/dev/null 2>&1
done
python3 - "$DIR" "$ROWS" <<'EOF'
import glob, re, subprocess, sys
directory, rows = sys.argv[1], int(sys.argv[2])
def load(frames):
    # The child (the renderer's side) is the larger of the two profiles.
    path = max(glob.glob(f"{directory}/f{frames}.*"), key=lambda p: len(open(p, 'rb').read()))
    out = subprocess.run(['callgrind_annotate', '--auto=no', '--threshold=100', path],
                         capture_output=True, text=True, check=True).stdout
    counts = {}
    for line in out.splitlines():
        m = re.match(r'\s*([\d,]+)\s+\(\s*[\d.]+%\)\s+(.*)', line)
        if m:
            name = m.group(2).split(' [')[0]
            counts[name] = counts.get(name, 0) + int(m.group(1).replace(',', ''))
    return counts
a, b = load(3), load(9)
frame = {k: (b.get(k, 0) - a.get(k, 0)) / 6 for k in set(a) | set(b)}
total = frame.pop('PROGRAM TOTALS')
print(f"{total / 1e6:.2f} M instructions a frame (AVX2 path)")
for name, n in sorted(frame.items(), key=lambda kv: -kv[1])[:rows]:
    print(f"{n / 1e6:9.2f} M {100 * n / total:5.1f} %  {name[-110:]}")
EOF
