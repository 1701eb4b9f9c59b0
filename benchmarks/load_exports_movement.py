"""Load the exports of `sss export` with movement's own loaders and print what they hold.

movement pulls in Qt and video stacks, so it is not a dependency of SSS; run this in a separate venv:

    python3 -m venv /tmp/movement_venv && /tmp/movement_venv/bin/pip install movement
    sss export out/skeleton.npz --to dlc -o exp/star --points 10          # and sleap, nwb, movement
    /tmp/movement_venv/bin/python benchmarks/load_exports_movement.py exp/star

It loads exp/star.csv, exp/star.h5 (DeepLabCut), exp/star.analysis.h5 (SLEAP), exp/star.nwb (NWB +
ndx-pose) and exp/star.nc (movement netCDF), validates each as a movement poses dataset and prints
its shape; it exits 1 if any of them fails to load.
"""
import argparse
import sys
from pathlib import Path

import movement
import numpy as np
import xarray as xr
from movement.io import load_poses
from movement.validators.datasets import ValidPosesInputs


def loaders(base: Path):
    """(label, file, function returning a movement poses dataset) for each export of ``base``."""
    with_name = lambda suffix: base.with_name(base.name + suffix)  # noqa: E731
    return [
        ("DeepLabCut CSV", with_name(".csv"), lambda f: load_poses.from_dlc_file(f)),
        ("DeepLabCut HDF5", with_name(".h5"), lambda f: load_poses.from_dlc_file(f)),
        ("SLEAP analysis HDF5", with_name(".analysis.h5"), lambda f: load_poses.from_sleap_file(f)),
        ("NWB + ndx-pose", with_name(".nwb"), lambda f: load_poses.from_nwb_file(f)),
        ("movement netCDF", with_name(".nc"), lambda f: xr.open_dataset(f)),
    ]


def describe(ds) -> str:
    ValidPosesInputs.validate(ds)
    conf = ds.confidence.values
    return (f"position {dict(ds.position.sizes)}, confidence {dict(ds.confidence.sizes)}, "
            f"individuals {[str(v) for v in ds.individuals.values][:5]}, keypoints {[str(v) for v in ds.keypoints.values][:3]}..., "
            f"NaN {np.isnan(ds.position.values).mean():.1%}, mean confidence {np.nanmean(conf):.3f}, "
            f"fps {ds.attrs.get('fps')}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base", nargs="+", help="export path without suffix (the -o of sss export)")
    args = parser.parse_args(argv)
    print(f"movement {movement.__version__}")
    failed = 0
    for base in map(Path, args.base):
        for label, path, load in loaders(base):
            try:
                print(f"{path}: {label}: {describe(load(path))}")
            except Exception as exc:  # report every format, then fail
                failed += 1
                print(f"{path}: {label}: FAILED {type(exc).__name__}: {exc}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
