"""A plain NumPy/SciPy dark-channel-prior dehazer (He, Sun, Tang 2009/2011 with the guided-filter
refinement of He, Sun, Tang 2010: patch 15, omega 0.95, t0 0.1, A the brightest R+G+B among the
0.1 % highest dark-channel pixels and their ties, grey guide r = 20, eps = 1e-3), run on the synthetic haze of
tests/cli_enhance.rs (`dcp_works_on_encoded_values_by_default_...`) on its encoded values and on
its linearised values. It prints the PSNR gain over the input for each, the figures that test's
comment quotes.

    pip install numpy scipy && python3 tools/enhance/plain_dcp.py
"""
import numpy as np
from scipy.ndimage import minimum_filter, uniform_filter


def guided(i, p, r, eps):
    mean = lambda x: uniform_filter(x, 2 * r + 1, mode="nearest")
    mi, mp = mean(i), mean(p)
    a = (mean(i * p) - mi * mp) / (mean(i * i) - mi * mi + eps)
    b = mp - a * mi
    return mean(a) * i + mean(b)


def dcp(img, omega=0.95, t0=0.1, patch=15):
    dark = minimum_filter(img.min(2), patch, mode="nearest")
    # The 0.1 % highest, with every pixel tied with the smallest of them.
    keep = max(1, int(np.ceil(dark.size * 0.001)))
    top = np.flatnonzero(dark.ravel() >= np.sort(dark.ravel())[-keep])
    flat = img.reshape(-1, 3)
    a = flat[top[np.argmax(flat[top].sum(1))]]
    raw = 1 - omega * minimum_filter((img / a).min(2), patch, mode="nearest")
    t = guided(img.mean(2), raw, 20, 1e-3)
    return (img - a) / np.maximum(t, t0)[..., None] + a


def decode(v):
    return np.where(v <= 0.04045, v / 12.92, ((v + 0.055) / 1.055) ** 2.4)


def encode(v):
    v = np.clip(v, 0, 1)
    return np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)


def psnr(a, b):
    return 10 * np.log10(1 / np.mean((a - b) ** 2))


h, w = 72, 96
y, x = np.mgrid[0:h, 0:w]
j = np.stack([0.5 + 0.3 * np.sin(x / 9.0 + c) * np.cos(y / 7.0 - c) for c in range(3)], 2)
j[(x % 5 == 0) & (y % 5 == 0)] *= 0.05
t = (0.25 + 0.65 * x / (w - 1))[..., None]
a = np.array([0.45, 0.75, 0.80])
hazy = np.round((j * t + a * (1 - t)) * 255) / 255
clean = np.round(j * 255) / 255
q = lambda v: np.round(np.clip(v, 0, 1) * 255) / 255
base = psnr(hazy, clean)
print(f"input {base:.2f} dB")
print(f"encoded gain {psnr(q(dcp(hazy)), clean) - base:.2f} dB")
print(f"linear gain {psnr(q(encode(dcp(decode(hazy)))), clean) - base:.2f} dB")
