"""A Turbid dataset folder: ``manifest.json`` (every frame's files with size and SHA-256) and
per frame ``NAME.exr`` (layers as dotted channels: ``R,G,B``, ``direct.R``, ..., ``normal.X``,
``Z``) and ``NAME.json`` (the sidecar: camera, pose, water, ``png_exposure``)."""

import hashlib
import json
import os

import numpy as np
import OpenEXR

# Layer name -> (EXR channel prefix, channels, scaled by the exposure).
LAYERS = {
    "image": ("", "RGB", True),
    "direct": ("direct.", "RGB", True),
    "backscatter": ("backscatter.", "RGB", True),
    "clean": ("clean.", "RGB", True),
    "transmission": ("transmission.", "RGB", False),
    "albedo": ("albedo.", "RGB", False),
    "normals": ("normal.", "XYZ", False),
    "range": ("", "Z", False),
}


class DatasetError(ValueError):
    """A dataset folder that cannot be read: the message names the file and the key."""


class ChecksumError(DatasetError):
    """A file whose size or SHA-256 differs from the manifest's."""


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def verify_manifest(root, manifest):
    """Checks every file the manifest lists; raises ChecksumError naming the first bad one."""
    for frame in manifest["frames"]:
        for rec in frame["files"]:
            path = os.path.join(root, rec["path"])
            if not os.path.isfile(path):
                raise ChecksumError(f"{path}: listed in manifest.json but missing")
            size = os.path.getsize(path)
            if size != rec["bytes"]:
                raise ChecksumError(f"{path}: {size} bytes, manifest.json says {rec['bytes']}")
            digest = _sha256(path)
            if digest != rec["sha256"]:
                raise ChecksumError(f"{path}: SHA-256 {digest}, manifest.json says {rec['sha256']}")


def read_exr_channels(path):
    """Returns {channel name: H x W float32 array} of an EXR file."""
    try:
        f = OpenEXR.File(path, separate_channels=True)
    except TypeError:  # OpenEXR before 3.3 has no separate_channels: group by hand below
        f = OpenEXR.File(path)
    except Exception as e:  # the binding raises plain exceptions for unreadable files
        raise DatasetError(f"{path}: not a readable EXR: {e}") from e
    with f:
        out = {}
        for name, ch in f.channels().items():
            px = np.asarray(ch.pixels, dtype=np.float32)
            if px.ndim == 3:  # "RGB" grouped: split back into channels
                for k, c in enumerate(name[-px.shape[2]:] if len(name) >= px.shape[2] else "RGBA"):
                    out[name[: -px.shape[2]] + c] = px[:, :, k]
            else:
                out[name] = px
        return out


class Frame:
    """One frame: ``image`` (I, H x W x 3), ``layers`` (name -> array; see LAYERS), the
    sidecar's ``camera``, ``pose`` and ``water``, the manifest's sampled ``parameters``."""

    def __init__(self, name, index, layers, sidecar, parameters):
        self.name = name
        self.index = index
        self.layers = layers
        self.sidecar = sidecar
        self.parameters = parameters
        self.exposure = float(sidecar.get("png_exposure", 1.0))
        self.camera = sidecar.get("camera", {})
        self.pose = sidecar.get("pose", {})
        self.water = sidecar.get("water", {})

    @property
    def image(self):
        """The degraded image I (linear RGB, exposed: the scale of the dataset's PNG)."""
        return self.layers["image"]

    def __repr__(self):
        h, w = self.image.shape[:2]
        return f"Frame({self.name!r}, {w}x{h}, layers={sorted(self.layers)})"


class TurbidDataset:
    """The frames of a dataset folder, in manifest order.

    ``verify``: check every file against the manifest when opening (ChecksumError if not);
    ``layers``: the layer names to read (default: all of LAYERS). Indexing and iteration read
    one frame at a time.
    """

    def __init__(self, root, verify=True, layers=None):
        self.root = os.fspath(root)
        path = os.path.join(self.root, "manifest.json")
        try:
            with open(path) as f:
                self.manifest = json.load(f)
        except FileNotFoundError as e:
            raise DatasetError(f"{path}: no manifest (a folder written by `turbid dataset`)") from e
        except json.JSONDecodeError as e:
            raise DatasetError(f"{path}: not JSON: {e}") from e
        if not isinstance(self.manifest.get("frames"), list):
            raise DatasetError(f"{path}: no 'frames' list")
        unknown = set(layers or ()) - set(LAYERS)
        if unknown:
            raise ValueError(f"unknown layers {sorted(unknown)} (known: {sorted(LAYERS)})")
        self.layer_names = list(layers) if layers else list(LAYERS)
        if "image" not in self.layer_names:
            self.layer_names.insert(0, "image")
        if verify:
            verify_manifest(self.root, self.manifest)

    @property
    def names(self):
        """The frames' names."""
        return [f["name"] for f in self.manifest["frames"]]

    def __len__(self):
        return len(self.manifest["frames"])

    def __getitem__(self, i):
        rec = self.manifest["frames"][i]
        name = rec["name"]
        exr = os.path.join(self.root, name + ".exr")
        side = os.path.join(self.root, name + ".json")
        try:
            with open(side) as f:
                sidecar = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            raise DatasetError(f"{side}: {e}") from e
        channels = read_exr_channels(exr)
        exposure = np.float32(sidecar.get("png_exposure", 1.0))
        layers = {}
        for layer in self.layer_names:
            prefix, names, exposed = LAYERS[layer]
            missing = [prefix + c for c in names if prefix + c not in channels]
            if missing:
                raise DatasetError(f"{exr}: no channel {missing[0]} (layer {layer})")
            planes = [channels[prefix + c] for c in names]
            arr = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
            layers[layer] = arr * exposure if exposed else arr
        return Frame(name, rec["index"], layers, sidecar, rec.get("parameters", {}))

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]
