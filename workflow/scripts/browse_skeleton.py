"""Downsample a full skeleton.npz to fewer points per curve (streamed: the full file may be GBs)."""
from sss.io.skeleton_file import downsample_skeleton
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    downsample_skeleton(snakemake.input[0], snakemake.output[0], snakemake.params.n_points)
    log.info("wrote %s (%d points per curve)", snakemake.output[0], snakemake.params.n_points)
