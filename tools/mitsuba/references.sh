#!/usr/bin/env bash
# Regenerates the committed Mitsuba references of renderer/tests/mitsuba_reference.rs:
# exports each scene with `turbid export mitsuba`, renders it with llvm_ad_spectral in 8
# independent parts, and copies the EXRs (mean + variance of the mean) and timings into
# renderer/tests/data/mitsuba/. About 15 minutes on 2 cores.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
VENV="${VENV:-/tmp/mitsuba-venv}"
OUT="${OUT:-/tmp/turbid-mitsuba-references}"
cargo build --release -p turbid --manifest-path "$ROOT/Cargo.toml"
S="$ROOT/tools/mitsuba/scenes"
"$VENV/bin/python" "$ROOT/tools/mitsuba/render.py" --out "$OUT/a" --spp 8192 --splits 8 "$S/absorbing.toml"
"$VENV/bin/python" "$ROOT/tools/mitsuba/render.py" --out "$OUT/b" --spp 16384 --splits 8 \
    "$S/spot-textured.toml" "$S/directional-slab.toml" "$S/hg.toml" "$S/petzold.toml"
"$VENV/bin/python" "$ROOT/tools/mitsuba/render.py" --out "$OUT/c" --spp 131072 --splits 8 "$S/spot-multiple.toml"
mkdir -p "$ROOT/renderer/tests/data/mitsuba"
cp "$OUT"/a/*.exr "$OUT"/b/*.exr "$OUT"/c/*.exr "$ROOT/renderer/tests/data/mitsuba/"
cp "$OUT/a/timings.json" "$ROOT/renderer/tests/data/mitsuba/timings-absorbing.json"
cp "$OUT/b/timings.json" "$ROOT/renderer/tests/data/mitsuba/timings.json"
