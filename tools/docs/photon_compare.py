"""Side by side of the default scene at 16 spp: the path tracer (top) and the photon estimator
(bottom), I (left) and the clean layer J (right), exposure 2, sRGB.

Usage: python tools/docs/photon_compare.py QUALITY_DIR OUT.png, where QUALITY_DIR is the --out of
`turbid bench --quality --scenes spot-seafloor --estimator photons --baseline-binary target/release/turbid`.
Needs numpy, OpenEXR and Pillow.
"""
import sys

import numpy as np
import OpenEXR
from PIL import Image


def layer(path, name):
    channels = OpenEXR.File(path).channels()
    return np.asarray(channels[name].pixels, dtype=np.float64)


def srgb(x):
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * x ** (1 / 2.4) - 0.055)


def main(quality_dir, out):
    rows = []
    for binary in ["baseline", "current"]:
        path = f"{quality_dir}/renders/{binary}/spot-seafloor/spp16-seed1.exr"
        tiles = [(srgb(2.0 * layer(path, name)) * 255).astype(np.uint8) for name in ["RGB", "clean"]]
        rows.append(np.concatenate(tiles, axis=1))
    Image.fromarray(np.concatenate(rows, axis=0)).save(out)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
