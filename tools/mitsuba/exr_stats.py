#!/usr/bin/env python3
"""Brightest pixel, 99.9th percentile and mean of the image (R, G, B), `direct.*` and
`backscatter.*` layers of Turbid EXRs: a firefly census.

    DRJIT_LIBLLVM_PATH=... /tmp/mitsuba-venv/bin/python tools/mitsuba/exr_stats.py FRAME.exr...

Reads the EXRs with Mitsuba's Bitmap (the virtualenv of setup.sh); one line per file.
"""
import sys

import mitsuba as mi
import numpy as np


def main():
    mi.set_variant("scalar_rgb")
    for path in sys.argv[1:]:
        layers = {name: np.nan_to_num(np.array(b)) for name, b in mi.Bitmap(path).split()}
        cells = []
        for name, label in (("<root>", "image"), ("direct", "direct"), ("backscatter", "backscatter")):
            if name not in layers:
                continue
            a = layers[name]
            a = a[..., :3] if a.ndim == 3 else a
            cells.append(f"{label}: max {a.max():.3g} p99.9 {np.percentile(a, 99.9):.3g} mean {a.mean():.3g}")
        print(path.split("/")[-1], " | ".join(cells))


if __name__ == "__main__":
    main()
