"""Images out: the sRGB curve, an 8-bit PNG writer on zlib alone, and
``write_prediction`` for ``turbid score`` (PNG: 8-bit sRGB; EXR: linear float)."""

import os
import struct
import zlib

import numpy as np


def srgb_encode(linear):
    """The sRGB transfer curve (IEC 61966-2-1) of linear values, clamped to [0, 1]."""
    x = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def srgb_decode(encoded):
    """The inverse of srgb_encode."""
    x = np.asarray(encoded, dtype=np.float64)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def _chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def write_png_rgb8(path, rgb8):
    """Writes an H x W x 3 uint8 array as a PNG."""
    rgb8 = np.ascontiguousarray(rgb8, dtype=np.uint8)
    h, w = rgb8.shape[:2]
    raw = b"".join(b"\x00" + rgb8[y].tobytes() for y in range(h))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(_chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(_chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(_chunk(b"IEND", b""))


def write_prediction(path, rgb):
    """Writes a method's output for ``turbid score``: ``rgb`` is H x W x 3 linear RGB on the
    scale of ``Frame.image``. ``.png``: 8-bit sRGB (clamped); ``.exr``: float32 as given."""
    path = os.fspath(path)
    rgb = np.asarray(rgb, dtype=np.float32)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"{path}: expected an H x W x 3 array, got shape {rgb.shape}")
    ext = os.path.splitext(path)[1].lower()
    if ext == ".png":
        write_png_rgb8(path, np.floor(srgb_encode(rgb) * 255.0 + 0.5).astype(np.uint8))
    elif ext == ".exr":
        import OpenEXR

        header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
        channels = {c: np.ascontiguousarray(rgb[:, :, k]) for k, c in enumerate("RGB")}
        with OpenEXR.File(header, channels) as f:
            f.write(path)
    else:
        raise ValueError(f"{path}: write .png or .exr")
