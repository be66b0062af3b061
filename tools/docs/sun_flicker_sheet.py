#!/usr/bin/env python3
"""Contact sheet of two sun-flicker sequences (e.g. 2 m and 8 m): for each, a row of frames and
below it the same frames' flicker-free truth, as written by `turbid render SCENE --frames N`.

    turbid render scenes/sun-waves.toml    --frames 24 --fps 12 --resolution 160x120 --out /tmp/sw2
    turbid render scenes/sun-waves-8m.toml --frames 24 --fps 12 --resolution 160x120 --out /tmp/sw8
    python tools/docs/sun_flicker_sheet.py /tmp/sw2 /tmp/sw8 --every 4 --out docs/sun-flicker-2m-8m.png

Needs Pillow (`pip install pillow`). Frames are read from each folder's sequence.json.
"""
import argparse
import json
from pathlib import Path

from PIL import Image, ImageDraw


def rows(folder: Path, every: int):
    seq = json.loads((folder / "sequence.json").read_text())
    recs = seq["frame_records"][::every]
    png = lambda files: Image.open(folder / next(f for f in files if f.endswith(".png"))).convert("RGB")
    return [png(r["files"]) for r in recs], [png(r["flat_files"]) for r in recs], [r["time_s"] for r in recs]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folders", type=Path, nargs="+")
    ap.add_argument("--every", type=int, default=4, help="show every k-th frame")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    blocks = [rows(f, args.every) for f in args.folders]
    w, h = blocks[0][0][0].size
    gap, label = 4, 14
    cols = max(len(b[0]) for b in blocks)
    sheet = Image.new("RGB", (cols * (w + gap) - gap, len(blocks) * (2 * (h + label) + gap)), "white")
    draw = ImageDraw.Draw(sheet)
    y = 0
    for folder, (frames, flats, times) in zip(args.folders, blocks):
        for name, imgs in (("waves", frames), ("flicker-free truth", flats)):
            draw.text((2, y + 1), f"{folder.name}: {name}", fill="black")
            for k, (im, t) in enumerate(zip(imgs, times)):
                sheet.paste(im, (k * (w + gap), y + label))
                if name == "waves":
                    draw.text((k * (w + gap) + 2, y + label + 2), f"t={t:.2f}s", fill="white")
            y += h + label
        y += gap
    sheet.save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
