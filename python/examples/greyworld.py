"""A PyTorch-style evaluation loop: load a rendered Turbid dataset, run a "model" (grey-world
white balance in numpy), and write one prediction per frame for ``turbid score``.

    python python/examples/greyworld.py DATASET PREDICTIONS
    turbid score --dataset DATASET --predictions PREDICTIONS --with-builtin --out REPORT

With torch installed the frames come through ``TorchDataset`` and a ``DataLoader``; without it,
through the plain iterator. Either way the predictions are the same.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import turbid_datasets as td  # noqa: E402  (installed with `pip install ./python`, or from here)


def grey_world(rgb):
    """Scales each channel so that its mean is the mean of the three (H x W x 3 linear RGB)."""
    means = rgb.reshape(-1, 3).mean(axis=0)
    return rgb * (means.mean() / np.maximum(means, 1e-8))


def frames(root):
    """(name, H x W x 3 image) per frame, through PyTorch when it is installed."""
    if td.TorchDataset is not None:
        from torch.utils.data import DataLoader

        loader = DataLoader(td.TorchDataset(root, layers=()), batch_size=1, shuffle=False)
        for batch in loader:
            yield batch["name"][0], batch["image"][0].permute(1, 2, 0).numpy()
    else:
        for frame in td.TurbidDataset(root, layers=["image"]):
            yield frame.name, frame.image


def main(root, out, ext=".png"):
    os.makedirs(out, exist_ok=True)
    n = 0
    for name, image in frames(root):
        td.write_prediction(os.path.join(out, name + ext), grey_world(image))
        n += 1
    print(f"wrote {n} grey-world predictions to {out}")


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit("usage: greyworld.py DATASET PREDICTIONS [.png|.exr]")
    main(*sys.argv[1:])
