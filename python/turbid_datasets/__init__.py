"""Reads Turbid's rendered datasets as numpy arrays (and, with PyTorch, as a Dataset).

Entry points: :class:`TurbidDataset` (frames of a dataset folder, checksums verified),
:class:`Frame` (one frame's image, truth layers, camera and water), :func:`write_prediction`
(an output image for ``turbid score``), and ``TorchDataset`` when torch is installed.
"""

from .dataset import (
    LAYERS,
    ChecksumError,
    DatasetError,
    Frame,
    TurbidDataset,
    read_exr_channels,
    verify_manifest,
)
from .images import srgb_decode, srgb_encode, write_prediction

try:  # The PyTorch wrapper only where torch is installed.
    from .torch_dataset import TorchDataset
except ImportError:  # pragma: no cover - depends on the environment
    TorchDataset = None

__all__ = [
    "LAYERS",
    "ChecksumError",
    "DatasetError",
    "Frame",
    "TorchDataset",
    "TurbidDataset",
    "read_exr_channels",
    "srgb_decode",
    "srgb_encode",
    "verify_manifest",
    "write_prediction",
]
