#!/usr/bin/env python3
"""The bias of the backscatter kernel (`render.backscatter_kernel`) on a rendered frame.

    turbid render SCENE --out DIR --name a --spp 256 --seed 1
    turbid render SCENE --out DIR --name b --spp 256 --seed 2
    python tools/backscatter_kernel_bias.py DIR/a.exr DIR/b.exr --radius 4 [--block 8]

The kernel is linear in B with weights that depend only on the pixel-centre ranges, so its bias
on a frame is S(B̄) − B̄ for the expected B̄: this script applies the kernel of
renderer/src/backscatter_kernel.rs (Epanechnikov in pixels, range weight 1 − ((t_q/t_p − 1)/τ)²,
τ = 3 %) to the mean of two path-traced renders of B without it, and reports the difference per
block of BLOCK × BLOCK pixels relative to the block's mean B, as an RMS and a maximum. The same
applied to half the two renders' difference is the noise floor of that figure, which is
subtracted in quadrature. Needs numpy and OpenEXR.
"""
import argparse

import numpy as np
import OpenEXR

TOLERANCE = 0.03


def load(path):
    channels = OpenEXR.File(path).channels()
    rgb = np.asarray(channels["backscatter"].pixels, dtype=np.float64)  # the layer, H × W × 3
    b = 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]
    return b, np.asarray(channels["Z"].pixels, dtype=np.float64)


def smooth(b, z, radius):
    """The kernel estimate of backscatter_kernel.rs on the luminance of B."""
    h, w = b.shape
    reach = int(np.ceil(radius)) - 1
    total, weights = np.zeros_like(b), np.zeros_like(b)
    finite = np.isfinite(z)
    for dy in range(-reach, reach + 1):
        for dx in range(-reach, reach + 1):
            k = 1.0 - (dx * dx + dy * dy) / radius**2
            if k <= 0:
                continue
            ys, xs = slice(max(0, -dy), min(h, h - dy)), slice(max(0, -dx), min(w, w - dx))
            yq, xq = slice(max(0, dy), min(h, h + dy)), slice(max(0, dx), min(w, w + dx))
            zp, zq = z[ys, xs], z[yq, xq]
            fp, fq = finite[ys, xs], finite[yq, xq]
            with np.errstate(invalid="ignore", divide="ignore"):
                u = (np.where(fp & fq, zq / np.where(fp, zp, 1.0), 1.0) - 1.0) / TOLERANCE
            g = np.where(fp & fq, np.clip(1.0 - u * u, 0.0, None), np.where(~fp & ~fq, 1.0, 0.0))
            total[ys, xs] += k * g * b[yq, xq]
            weights[ys, xs] += k * g
    return total / weights


def blocks(v, n):
    h, w = v.shape
    return v[: h // n * n, : w // n * n].reshape(h // n, n, w // n, n).mean(axis=(1, 3))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--radius", type=float, default=4.0)
    ap.add_argument("--block", type=int, default=8)
    args = ap.parse_args()
    (ba, z), (bb, _) = load(args.a), load(args.b)
    mean, half_diff = 0.5 * (ba + bb), 0.5 * (ba - bb)
    bias = blocks(smooth(mean, z, args.radius) - mean, args.block)
    floor = blocks(smooth(half_diff, z, args.radius) - half_diff, args.block)
    ref = blocks(mean, args.block)
    rel, rel_floor = bias / ref, floor / ref
    rms = np.sqrt(max(0.0, np.mean(rel**2) - np.mean(rel_floor**2)))
    print(f"radius {args.radius} px, {args.block}x{args.block} blocks: bias RMS {100 * rms:.2f} % "
          f"(raw {100 * np.sqrt(np.mean(rel ** 2)):.2f} %, noise floor {100 * np.sqrt(np.mean(rel_floor ** 2)):.2f} %), "
          f"largest |bias| {100 * np.abs(rel).max():.2f} % (floor's largest {100 * np.abs(rel_floor).max():.2f} %), "
          f"image mean {100 * (np.mean(smooth(mean, z, args.radius)) / np.mean(mean) - 1):+.3f} %")


if __name__ == "__main__":
    main()
