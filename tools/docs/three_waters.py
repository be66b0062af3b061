#!/usr/bin/env python3
"""docs/three-waters.png: the default scene (scenes/spot-seafloor.toml) in the clear-ocean,
coastal and harbour presets, side by side.

    cargo build --release && python tools/docs/three_waters.py [--spp 256] [--out docs/three-waters.png]

Each panel is the scene file with its [water] table replaced by the preset, keeping the scene's
phase function (Henyey–Greenstein g = 0.9) and its [render] settings (photons for J, the
backscatter kernel for B, until rho(I) and rho(clean) <= 2 % with --spp the cap), rendered by
`target/release/turbid render` and read back from its sRGB PNG preview; the spp and noise each
panel reached are printed. Needs Pillow.
"""
import argparse
import json
import re
import subprocess
import tempfile
from pathlib import Path

from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
PRESETS = ("clear-ocean", "coastal", "harbour")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "three-waters.png")
    ap.add_argument("--turbid", type=Path, default=ROOT / "target" / "release" / "turbid")
    args = ap.parse_args()
    scene = (ROOT / "scenes" / "spot-seafloor.toml").read_text()
    water = re.search(r"^\[water\]\n(?:[^\[\n].*\n)*", scene, re.M)
    phase = re.search(r"^phase = .*$", water.group(0), re.M).group(0)
    panels = []
    with tempfile.TemporaryDirectory() as tmp:
        for preset in PRESETS:
            toml = Path(tmp) / f"{preset}.toml"
            toml.write_text(scene[: water.start()] + f'[water]\npreset = "{preset}"\n{phase}\n\n' + scene[water.end():])
            subprocess.run([str(args.turbid), "render", str(toml), "--out", tmp, "--spp", str(args.spp)], check=True)
            stats = json.loads((Path(tmp) / f"{preset}.json").read_text())["stats"]
            print(f"{preset}: {stats['spp']} spp, noise {stats.get('noise')}, {stats['seconds']:.1f} s")
            panels.append(Image.open(Path(tmp) / f"{preset}.png").convert("RGB"))
    w, h = panels[0].size
    sheet = Image.new("RGB", (w * len(panels), h))
    for i, p in enumerate(panels):
        sheet.paste(p, (i * w, 0))
    sheet.save(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
