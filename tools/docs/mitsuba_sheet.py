"""Stack the Mitsuba comparison's side-by-side PNGs into docs/mitsuba/side-by-side.png.

Usage (Pillow needed):
    TURBID_SIDE_BY_SIDE=/tmp/sbs cargo test --release -p turbid-render --test mitsuba_reference
    python tools/docs/mitsuba_sheet.py /tmp/sbs docs/mitsuba/side-by-side.png

Each input is Turbid (left) beside Mitsuba llvm_ad_spectral (right) at the reference resolution
(64x48); the sheet shows them 4x enlarged (nearest neighbour), one scene a row, labelled.
"""

import sys

from PIL import Image, ImageDraw

SCENES = ["absorbing", "spot-textured", "directional-slab", "hg", "petzold"]
SCALE = 4
LABEL = 16


def main(src: str, out_path: str) -> None:
    ims = [Image.open(f"{src}/{n}.png").convert("RGB") for n in SCENES]
    w = max(i.width for i in ims) * SCALE
    out = Image.new("RGB", (w, sum(i.height * SCALE + LABEL for i in ims)), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    y = 0
    for name, im in zip(SCENES, ims):
        draw.text((4, y + 2), f"{name}: Turbid (left), Mitsuba llvm_ad_spectral (right)", fill=(0, 0, 0))
        out.paste(im.resize((im.width * SCALE, im.height * SCALE), Image.NEAREST), (0, y + LABEL))
        y += im.height * SCALE + LABEL
    out.save(out_path)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
