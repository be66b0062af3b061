#!/usr/bin/env python3
"""RMSE of Turbid renders against a converged reference, for comparing estimators at equal spp.

    # a reference: two half renders at REF_SPP with seeds 1001 and 1002 (their difference
    # estimates the reference's own noise, which is subtracted from every RMSE²)
    python tools/rmse_vs_reference.py ref --turbid target/release/turbid --spp 512 --out /tmp/ref SCENE.toml
    # RMSE, seconds (the pixel loop's, from the sidecar) and mean of REPEATS renders (seeds 10, 11, ...)
    # of each binary; the median, min and max RMSE are printed
    python tools/rmse_vs_reference.py eval --ref /tmp/ref --spp 32 --repeats 5 SCENE.toml BINARY...

The Russian-roulette rules were compared with it (figures in docs/measurements.md,
renderer/src/description.rs). Reads the `R,G,B` layers of the EXRs; needs numpy and OpenEXR
(`pip install numpy OpenEXR`).
"""
import argparse
import json
import subprocess
import tempfile
from pathlib import Path

import Imath
import numpy as np
import OpenEXR


def read_rgb(path):
    f = OpenEXR.InputFile(str(path))
    dw = f.header()["dataWindow"]
    w, h = dw.max.x - dw.min.x + 1, dw.max.y - dw.min.y + 1
    pt = Imath.PixelType(Imath.PixelType.FLOAT)
    return np.stack([np.frombuffer(f.channel(c, pt), np.float32).reshape(h, w) for c in "RGB"], -1).astype(np.float64)


def render(binary, scene, spp, seed, out):
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run([str(binary), "render", str(scene), "--out", str(out), "--spp", str(spp), "--seed", str(seed)],
                   check=True, capture_output=True)
    stem = Path(scene).stem
    return read_rgb(out / f"{stem}.exr"), json.loads((out / f"{stem}.json").read_text())["stats"]["seconds"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="mode", required=True)
    r = sub.add_parser("ref")
    r.add_argument("--turbid", type=Path, default=Path("target/release/turbid"))
    r.add_argument("--spp", type=int, default=512)
    r.add_argument("--out", type=Path, required=True)
    r.add_argument("scene", type=Path)
    e = sub.add_parser("eval")
    e.add_argument("--ref", type=Path, required=True)
    e.add_argument("--spp", type=int, default=32)
    e.add_argument("--repeats", type=int, default=5)
    e.add_argument("scene", type=Path)
    e.add_argument("binaries", type=Path, nargs="+")
    args = ap.parse_args()
    if args.mode == "ref":
        a, _ = render(args.turbid, args.scene, args.spp // 2, 1001, args.out / "r1")
        b, _ = render(args.turbid, args.scene, args.spp // 2, 1002, args.out / "r2")
        np.save(args.out / "ref.npy", 0.5 * (a + b))
        np.save(args.out / "refvar.npy", np.array(np.mean((a - b) ** 2) / 4.0))
        return
    ref, ref_var = np.load(args.ref / "ref.npy"), float(np.load(args.ref / "refvar.npy"))
    with tempfile.TemporaryDirectory() as tmp:
        for i, binary in enumerate(args.binaries):
            errs, secs, means = [], [], []
            for k in range(args.repeats):
                img, s = render(binary, args.scene, args.spp, 10 + k, Path(tmp) / str(i))
                errs.append(float(np.sqrt(max(np.mean((img - ref) ** 2) - ref_var, 0.0))))
                secs.append(s)
                means.append(float(img.mean()))
            print(f"{args.scene.stem} {binary} spp {args.spp}: RMSE median {np.median(errs):.4f} "
                  f"(min {min(errs):.4f}, max {max(errs):.4f}), seconds {np.median(secs):.2f}, "
                  f"mean {np.mean(means):.4f} (reference {ref.mean():.4f})")


if __name__ == "__main__":
    main()
