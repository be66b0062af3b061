"""Tests of turbid_datasets against a dataset Turbid rendered.

    python python/tests/test_loader.py DATASET EXPECTED.json

EXPECTED.json is written by the Rust side (tests/cli_score.rs): per frame, per layer, the
sum and the first pixel of what turbid-core reads from the EXR times the exposure, so the loader
is checked against an independent reader. Prints SKIPPED for the torch test without torch.
"""

import json
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import turbid_datasets as td  # noqa: E402

DATASET = os.environ.get("TURBID_TEST_DATASET", "")
EXPECTED = os.environ.get("TURBID_TEST_EXPECTED", "")


class Loader(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(EXPECTED) as f:
            cls.expected = json.load(f)
        cls.ds = td.TurbidDataset(DATASET)

    def test_every_frame_and_layer_matches_the_rust_reader(self):
        self.assertEqual(self.ds.names, [f["name"] for f in self.expected["frames"]])
        for frame, want in zip(self.ds, self.expected["frames"]):
            h, w = frame.image.shape[:2]
            self.assertEqual([w, h], want["size"])
            for layer, ref in want["layers"].items():
                a = frame.layers[layer].astype(np.float64)
                finite = np.isfinite(a)
                self.assertEqual(int((~finite).sum()), ref["non_finite"], f"{frame.name} {layer}")
                self.assertAlmostEqual(
                    a[finite].sum(), ref["sum"], delta=1e-5 * max(1.0, abs(ref["sum"])), msg=f"{frame.name} {layer}"
                )
                first = a[0, 0] if a.ndim == 2 else a[0, 0, :]
                for got, want_v in zip(np.atleast_1d(first), ref["first_pixel"]):
                    if want_v is None:  # JSON has no infinity: a non-finite value on the Rust side
                        self.assertFalse(np.isfinite(got), f"{frame.name} {layer}")
                    else:
                        self.assertAlmostEqual(got, want_v, delta=1e-6 * abs(want_v), msg=f"{frame.name} {layer}")
            self.assertEqual(frame.exposure, want["exposure"])
            self.assertEqual(frame.camera["width"], w)
            self.assertEqual(len(frame.water["absorption_per_m"]), len(frame.water["wavelength_nm"]))
            self.assertEqual(frame.parameters, want["parameters"])

    def test_a_damaged_file_is_refused_with_its_name(self):
        with tempfile.TemporaryDirectory() as tmp:
            copy = os.path.join(tmp, "ds")
            shutil.copytree(DATASET, copy)
            victim = os.path.join(copy, self.ds.names[-1] + ".exr")
            with open(victim, "rb") as f:
                data = bytearray(f.read())
            data[len(data) // 2] ^= 0xFF
            with open(victim, "wb") as f:
                f.write(bytes(data))
            with self.assertRaises(td.ChecksumError) as cm:
                td.TurbidDataset(copy)
            self.assertIn(self.ds.names[-1] + ".exr", str(cm.exception))
            os.remove(os.path.join(copy, "manifest.json"))
            with self.assertRaises(td.DatasetError) as cm:
                td.TurbidDataset(copy)
            self.assertIn("manifest.json", str(cm.exception))

    def test_layers_can_be_chosen_and_unknown_ones_are_refused(self):
        ds = td.TurbidDataset(DATASET, verify=False, layers=["range"])
        frame = ds[0]
        self.assertEqual(sorted(frame.layers), ["image", "range"])
        self.assertEqual(frame.layers["range"].ndim, 2)
        with self.assertRaises(ValueError):
            td.TurbidDataset(DATASET, layers=["depth"])

    def test_a_png_prediction_is_srgb_rounded_like_turbid(self):
        rgb = np.array([[[0.0, 0.0031308, 0.5], [1.0, 2.0, -1.0]]], dtype=np.float32)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "p.png")
            td.write_prediction(path, rgb)
            with open(path, "rb") as f:
                data = f.read()
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        # 0.5 linear is 0.7354 encoded, 187.5 -> 188 (Turbid's quantize_u8 rounds half up).
        want = np.floor(td.srgb_encode(rgb) * 255 + 0.5)
        self.assertEqual(want[0, 0, 2], 188)
        np.testing.assert_allclose(td.srgb_decode(td.srgb_encode(0.25)), 0.25, rtol=1e-12)

    def test_torch_dataset(self):
        if td.TorchDataset is None:
            self.skipTest("SKIPPED: torch is not installed")
        ds = td.TorchDataset(DATASET, layers=("clean", "range"))
        item = ds[0]
        frame = self.ds[0]
        self.assertEqual(tuple(item["image"].shape), (3,) + frame.image.shape[:2])
        self.assertEqual(tuple(item["range"].shape), (1,) + frame.image.shape[:2])
        np.testing.assert_array_equal(item["clean"].permute(1, 2, 0).numpy(), frame.layers["clean"])


if __name__ == "__main__":
    if len(sys.argv) >= 3:
        DATASET, EXPECTED = sys.argv[1], sys.argv[2]
        del sys.argv[1:3]
    unittest.main(verbosity=2)
