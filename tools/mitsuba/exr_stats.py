#!/usr/bin/env python3
"""Brightest pixel, 99.9th percentile and mean of the image (R, G, B), `direct.*` and
`backscatter.*` layers of Turbid EXRs, and the percentage of pixels whose mean over R, G, B is
more than twice the median of its 5 × 5 neighbourhood (`speckle`): a firefly census.

    DRJIT_LIBLLVM_PATH=... /tmp/mitsuba-venv/bin/python tools/mitsuba/exr_stats.py FRAME.exr...

Reads the EXRs with Mitsuba's Bitmap (the virtualenv of setup.sh); one line per file.
"""
import sys

import mitsuba as mi
import numpy as np


def speckle(lum):
    """Percentage of pixels above twice the median of their 5 x 5 neighbourhood (edges replicated)."""
    padded = np.pad(lum, 2, mode="edge")
    windows = np.lib.stride_tricks.sliding_window_view(padded, (5, 5)).reshape(lum.shape + (25,))
    return 100.0 * np.mean(lum > 2.0 * np.median(windows, axis=-1))


def main():
    mi.set_variant("scalar_rgb")
    for path in sys.argv[1:]:
        cells = []
        layers = dict(mi.Bitmap(path).split())
        for name, label in (("<root>", "image"), ("direct", "direct"), ("backscatter", "backscatter")):
            if name not in layers:
                continue
            # The root layer also holds Z (range, inf where a ray escapes): pick R, G, B by name.
            channels = [f.name for f in layers[name].struct_()]
            a = np.array(layers[name])[..., [channels.index(c) for c in ("R", "G", "B")]]
            a = np.nan_to_num(a, posinf=0.0, neginf=0.0)
            cells.append(f"{label}: max {a.max():.3g} p99.9 {np.percentile(a, 99.9):.3g} mean {a.mean():.3g} "
                         f"speckle {speckle(a.mean(axis=-1)):.2f} %")
        print(path.split("/")[-1], " | ".join(cells))


if __name__ == "__main__":
    main()
