#!/usr/bin/env python3
"""Turbid vs Mitsuba 3 on the same spot-light scene (scenes/bench-spot.toml, 256x192), on this
machine, in one run: paths/s at equal spp, and RMSE against a converged reference at equal time.

- Turbid: `turbid render` (release build); time = the pixel loop's seconds from the sidecar
  (scene build and file writing excluded).
- Mitsuba: `mi.render` of the exported scene after a 1-spp warm-up render (kernel compilation
  excluded); variants llvm_ad_spectral (the fastest spectral CPU variant) and llvm_ad_rgb.
- Reference: Turbid at --ref-spp with another seed (Turbid agrees with Mitsuba on the
  cross-validation scenes, renderer/tests/mitsuba_reference.rs); its own noise variance is
  subtracted from each RMSE^2 (estimated from two half-renders).
- Equal time: each renderer gets the wall time Mitsuba llvm_ad_spectral took at --spp; Turbid's
  spp is set from its measured paths/s to fill that time.
- Equal error: Mitsuba llvm_ad_spectral keeps rendering --spp passes (new seeds, averaged) until
  its RMSE is at most Turbid's at --spp, or until --max-error-spp; the spp (and time) where it
  meets that RMSE is interpolated in log-log between the two checkpoints that bracket it
  (RMSE ~ spp^-1/2 beyond the last one if it never does, flagged as extrapolated). The ratio of
  that time to Turbid's is the speed-up at equal error; when Mitsuba never gets there, its time
  at --max-error-spp over Turbid's is a measured lower bound of it (Mitsuba's firefly-dominated
  RMSE does not fall as spp^-1/2 reliably, so the bound is the figure to quote). equal-error.png
  shows Turbid at --spp, Mitsuba at --spp and at its last checkpoint, and the reference.
Each measurement at --spp is repeated --repeats times and the median is reported.

    python tools/mitsuba/bench.py --out DIR [--spp 16] [--repeats 3] [--ref-spp 512] [--max-error-spp 4096]
"""
import argparse
import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "tools" / "mitsuba" / "scenes" / "bench-spot.toml"


def read_rgb(mi, path):
    bmp = mi.Bitmap(str(path))
    names = [f.name for f in bmp.struct_()]
    arr = np.array(bmp, dtype=np.float64)
    return arr[..., [names.index(c) for c in ("R", "G", "B")]]


def turbid(binary, out, spp, seed):
    out.mkdir(parents=True, exist_ok=True)
    subprocess.run([str(binary), "render", str(SCENE), "--out", str(out), "--spp", str(spp), "--seed", str(seed)],
                   check=True, capture_output=True)
    meta = json.loads((out / f"{SCENE.stem}.json").read_text())
    return out / f"{SCENE.stem}.exr", meta["stats"]["seconds"], meta["stats"]["paths"]


def rmse(img, ref, ref_var):
    return float(np.sqrt(max(np.mean((img - ref) ** 2) - ref_var, 0.0)))


def region_difference(img, ref, n=4):
    """Max over an n x n grid of regions of |mean(img) - mean(ref)| / mean(ref) (luminance-like
    mean of R, G, B), the cross-validation tests' measure of agreement."""
    h, w = ref.shape[:2]
    worst = 0.0
    for i in range(n):
        for j in range(n):
            sl = (slice(i * h // n, (i + 1) * h // n), slice(j * w // n, (j + 1) * w // n))
            m_ref = float(ref[sl].mean())
            if m_ref > 0.0:
                worst = max(worst, abs(float(img[sl].mean()) - m_ref) / m_ref)
    return worst


def write_sheet(mi, path, images):
    """The linear-RGB images side by side as one sRGB PNG, all at one exposure: the last image's
    99.5th percentile maps to white."""
    scale = 1.0 / max(float(np.percentile(images[-1], 99.5)), 1e-12)
    sheet = np.concatenate([np.clip(i * scale, 0.0, None) for i in images], axis=1).astype(np.float32)
    bmp = mi.Bitmap(sheet, mi.Bitmap.PixelFormat.RGB)
    bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True).write(str(path))


def mitsuba_to_error(mi, xml, args, ref, ref_var, target):
    """Mitsuba llvm_ad_spectral, --spp passes averaged, checkpointed at --spp x 4^k, until its RMSE
    is at most `target`: the spp and seconds at which it is, interpolated (module doc)."""
    mi.set_variant("llvm_ad_spectral")
    scene = mi.load_file(str(xml), spp=args.spp)
    mi.render(scene, spp=1, seed=999)  # compile the kernels
    acc, secs, passes, checkpoints, halves = None, 0.0, 0, [], [None, None]
    next_check = args.spp
    while True:
        t0 = time.perf_counter()
        img = np.array(mi.render(scene, spp=args.spp, seed=5000 + passes), dtype=np.float64)[..., :3]
        secs += time.perf_counter() - t0
        acc = img if acc is None else acc + img
        # Even and odd passes apart too: their difference is Mitsuba's own noise.
        halves[passes % 2] = img if halves[passes % 2] is None else halves[passes % 2] + img
        passes += 1
        spp = passes * args.spp
        if spp < next_check:
            continue
        checkpoints.append({"spp": spp, "seconds": secs, "rmse": rmse(acc / passes, ref, ref_var)})
        next_check *= 4
        if checkpoints[-1]["rmse"] <= target or next_check > args.max_error_spp:
            break
    last = checkpoints[-1]
    if target <= 0.0:
        raise SystemExit("Turbid's RMSE is 0 (its noise equals the reference's): no error to match")
    if last["rmse"] <= target and len(checkpoints) > 1 and checkpoints[-2]["rmse"] > target:
        prev = checkpoints[-2]
        # log RMSE linear in log spp between the bracketing checkpoints.
        f = np.log(prev["rmse"] / target) / np.log(prev["rmse"] / last["rmse"])
        spp = float(np.exp(np.log(prev["spp"]) + f * np.log(last["spp"] / prev["spp"])))
        extrapolated = False
    elif last["rmse"] <= target:
        spp, extrapolated = float(last["spp"]), False
    else:
        spp, extrapolated = last["spp"] * (last["rmse"] / target) ** 2, True
    return {"rmse": target, "mitsuba_spp": spp, "mitsuba_seconds": last["seconds"] * spp / last["spp"],
            "extrapolated": extrapolated, "checkpoints": checkpoints,
            # Region means of one half against the other: how far Mitsuba's noise alone moves them.
            "half_region_mean_relative_difference": region_difference(halves[0], halves[1]) if passes > 1 else None,
            }, acc / passes


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ref-spp", type=int, default=512)
    ap.add_argument("--max-error-spp", type=int, default=4096)
    ap.add_argument("--turbid", type=Path, default=REPO / "target" / "release" / "turbid")
    args = ap.parse_args()
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        for c in ["/usr/lib/llvm-19/lib/libLLVM.so.1", "/usr/lib/x86_64-linux-gnu/libLLVM.so.19.1"]:
            if os.path.exists(c):
                os.environ["DRJIT_LIBLLVM_PATH"] = c
                break
    import mitsuba as mi

    args.out.mkdir(parents=True, exist_ok=True)
    xml = args.out / "xml" / "bench-spot.xml"
    xml.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run([str(args.turbid), "export", "mitsuba", str(SCENE), "--out", str(xml)], check=True,
                   capture_output=True)

    mi.set_variant("scalar_rgb")
    # Converged reference: two half renders (their difference estimates the reference's noise).
    r1, _, _ = turbid(args.turbid, args.out / "ref1", args.ref_spp // 2, 1001)
    r2, _, _ = turbid(args.turbid, args.out / "ref2", args.ref_spp // 2, 1002)
    a, b = read_rgb(mi, r1), read_rgb(mi, r2)
    ref = 0.5 * (a + b)
    ref_var = float(np.mean((a - b) ** 2) / 4.0)

    rows = {}
    # Turbid at equal spp.
    t_secs, t_rmse, paths = [], [], 0
    for k in range(args.repeats):
        exr, secs, paths = turbid(args.turbid, args.out / f"turbid{k}", args.spp, 10 + k)
        mi.set_variant("scalar_rgb")
        t_secs.append(secs)
        img = read_rgb(mi, exr)
        t_rmse.append(rmse(img, ref, ref_var))
        if k == 0:
            panels = {"turbid": img}
    rows["turbid"] = {"spp": args.spp, "seconds": statistics.median(t_secs),
                      "paths_per_second": paths / statistics.median(t_secs), "rmse": statistics.median(t_rmse)}

    for variant in ["llvm_ad_spectral", "llvm_ad_rgb"]:
        mi.set_variant(variant)
        scene = mi.load_file(str(xml), spp=args.spp)
        mi.render(scene, spp=1, seed=999)  # compile the kernels
        secs, errs = [], []
        for k in range(args.repeats):
            t0 = time.perf_counter()
            img = np.array(mi.render(scene, spp=args.spp, seed=k), dtype=np.float64)[..., :3]
            secs.append(time.perf_counter() - t0)
            errs.append(rmse(img, ref, ref_var))
            if k == 0:
                panels[variant] = img
        h, w = img.shape[:2]
        rows[f"mitsuba_{variant}"] = {"spp": args.spp, "seconds": statistics.median(secs),
                                      "paths_per_second": w * h * args.spp / statistics.median(secs),
                                      "rmse": statistics.median(errs)}

    # Turbid at Mitsuba llvm_ad_spectral's time.
    budget = rows["mitsuba_llvm_ad_spectral"]["seconds"]
    spp_eq = max(1, int(round(args.spp * budget / rows["turbid"]["seconds"])))
    mi.set_variant("scalar_rgb")
    e_secs, e_rmse = [], []
    for k in range(args.repeats):
        exr, secs, _ = turbid(args.turbid, args.out / f"turbid_eq{k}", spp_eq, 20 + k)
        e_secs.append(secs)
        e_rmse.append(rmse(read_rgb(mi, exr), ref, ref_var))
    rows["turbid_equal_time"] = {"spp": spp_eq, "seconds": statistics.median(e_secs),
                                 "paths_per_second": 256 * 192 * spp_eq / statistics.median(e_secs),
                                 "rmse": statistics.median(e_rmse)}

    equal_error, mitsuba_long = mitsuba_to_error(mi, xml, args, ref, ref_var, rows["turbid"]["rmse"])
    equal_error["turbid_seconds"] = rows["turbid"]["seconds"]
    equal_error["speedup"] = equal_error["mitsuba_seconds"] / rows["turbid"]["seconds"]
    # A bound only when Mitsuba never reached the error (else the interpolated speed-up is the figure).
    equal_error["speedup_lower_bound"] = (equal_error["checkpoints"][-1]["seconds"] / rows["turbid"]["seconds"]
                                          if equal_error["extrapolated"] else None)
    # Whether Mitsuba's long render converges to the reference: the 4x4 regions' means, next to
    # how far its own noise moves them (its even passes against its odd ones).
    equal_error["region_mean_relative_difference"] = region_difference(mitsuba_long, ref)

    ms = rows["mitsuba_llvm_ad_spectral"]
    summary = {
        "scene": str(SCENE.relative_to(REPO)), "resolution": [256, 192], "repeats": args.repeats,
        "reference_spp": args.ref_spp, "mitsuba": mi.__version__, "cores": os.cpu_count(), "rows": rows,
        "paths_per_second_ratio": rows["turbid"]["paths_per_second"] / ms["paths_per_second"],
        "equal_time_rmse_ratio": rows["turbid_equal_time"]["rmse"] / ms["rmse"],
        "equal_error": equal_error,
    }
    last = equal_error["checkpoints"][-1]
    write_sheet(mi, args.out / "equal-error.png", [panels["turbid"], panels["llvm_ad_spectral"], mitsuba_long, ref])
    lines_png = (f"equal-error.png, left to right: Turbid {args.spp} spp ({rows['turbid']['seconds']:.1f} s), "
                 f"Mitsuba llvm_ad_spectral {args.spp} spp ({ms['seconds']:.1f} s), Mitsuba {last['spp']} spp "
                 f"({last['seconds']:.0f} s), the reference (Turbid {args.ref_spp} spp)")
    (args.out / "bench.json").write_text(json.dumps(summary, indent=2) + "\n")
    lines = ["| renderer | spp | seconds (median) | Mpaths/s | RMSE vs reference |", "|---|---|---|---|---|"]
    for name, r in rows.items():
        lines.append(f"| {name} | {r['spp']} | {r['seconds']:.2f} | {r['paths_per_second'] / 1e6:.3f} | {r['rmse']:.5f} |")
    lines.append("")
    lines.append(f"Turbid / Mitsuba llvm_ad_spectral paths/s: {summary['paths_per_second_ratio']:.2f}x; "
                 f"equal-time RMSE ratio: {summary['equal_time_rmse_ratio']:.3f}")
    lines.append("")
    lines.append("Mitsuba llvm_ad_spectral toward Turbid's RMSE at equal spp (spp, seconds, RMSE): "
                 + ", ".join(f"{c['spp']} / {c['seconds']:.1f} s / {c['rmse']:.5f}" for c in equal_error["checkpoints"]))
    how = "extrapolated as spp^-1/2" if equal_error["extrapolated"] else "interpolated"
    lines.append(f"Equal error ({equal_error['rmse']:.5f}): Mitsuba needs {equal_error['mitsuba_spp']:.0f} spp, "
                 f"{equal_error['mitsuba_seconds']:.1f} s ({how}); Turbid {args.spp} spp, "
                 f"{equal_error['turbid_seconds']:.2f} s: Turbid {equal_error['speedup']:.0f}x faster at equal error")
    half = equal_error["half_region_mean_relative_difference"]
    lines.append(f"Mitsuba's last checkpoint against the reference: 4x4 region means within "
                 f"{100 * equal_error['region_mean_relative_difference']:.1f} %"
                 + (f" (its two halves against each other: {100 * half:.1f} %)" if half is not None else ""))
    if equal_error["extrapolated"]:
        last = equal_error["checkpoints"][-1]
        lines.append(f"Measured bound: Mitsuba at {last['spp']} spp ({last['seconds']:.1f} s) still has "
                     f"{last['rmse'] / equal_error['rmse']:.1f}x Turbid's RMSE: Turbid at least "
                     f"{equal_error['speedup_lower_bound']:.0f}x faster at equal error")
    lines.append(lines_png)
    (args.out / "bench.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
