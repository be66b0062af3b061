#!/usr/bin/env python3
"""docs/enhance-small-contact-sheet.png: the 24 frames of the enhance-small dataset in a grid.

    cargo run --release -- dataset scenes/datasets/enhance-small.toml --out DIR
    python tools/docs/contact_sheet.py DIR [--columns 4] [--scale 1.6] [--out docs/enhance-small-contact-sheet.png]

(`turbid demo` renders the same frames into demo/datasets/enhance-small.) Frames are the
dataset's sRGB PNGs in frame order, `--columns` to a row (the spec's design varies the water
fastest, so each column is one water: clear oceanic, coastal, green coastal, harbour; each row one
range and light setup), scaled by nearest neighbour. The spp and the noise each frame reached
(its sidecar's `stats`) are printed. Needs Pillow.
"""
import argparse
import json
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset", type=Path)
    ap.add_argument("--columns", type=int, default=4)
    ap.add_argument("--scale", type=float, default=1.6)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "enhance-small-contact-sheet.png")
    args = ap.parse_args()
    pngs = sorted(args.dataset.glob("frame-*.png"))
    if not pngs:
        raise SystemExit(f"{args.dataset}: no frame-*.png")
    frames = [Image.open(p).convert("RGB") for p in pngs]
    w, h = (round(v * args.scale) for v in frames[0].size)
    rows = -(-len(frames) // args.columns)
    sheet = Image.new("RGB", (w * args.columns, h * rows))
    for i, (png, frame) in enumerate(zip(pngs, frames)):
        sheet.paste(frame.resize((w, h), Image.NEAREST), ((i % args.columns) * w, (i // args.columns) * h))
        stats = json.loads(png.with_suffix(".json").read_text())["stats"]
        noise = stats.get("noise") or {}
        print(f"{png.stem}: {stats['spp']} spp, rho(I) {100 * noise.get('image', float('nan')):.1f} %, "
              f"rho(clean) {100 * noise.get('clean', float('nan')):.1f} %")
    sheet.save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
