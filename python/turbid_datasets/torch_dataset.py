"""``TorchDataset``: a TurbidDataset as a ``torch.utils.data.Dataset`` (imports torch)."""

import numpy as np
import torch
from torch.utils.data import Dataset

from .dataset import TurbidDataset


class TorchDataset(Dataset):
    """Items are dicts: ``image`` and each layer of ``layers`` as float32 tensors, C x H x W
    (``range`` 1 x H x W), and ``name``; ``transform(item) -> item`` is applied last."""

    def __init__(self, root, layers=("clean",), transform=None, verify=True):
        self.frames = TurbidDataset(root, verify=verify, layers=list(layers))
        self.layers = list(layers)
        self.transform = transform

    def __len__(self):
        return len(self.frames)

    def __getitem__(self, i):
        frame = self.frames[i]
        item = {"name": frame.name}
        for layer in ["image"] + [l for l in self.layers if l != "image"]:
            a = frame.layers[layer]
            a = a[None] if a.ndim == 2 else np.transpose(a, (2, 0, 1))
            item[layer] = torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))
        return self.transform(item) if self.transform else item
