"""One export of a case's skeleton (sss.io.export.export): DeepLabCut, SLEAP, NWB or movement."""
from sss.io.export import export
from sss.io.skeleton_file import open_points
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    n = open_points(snakemake.input.skeleton).shape[-2]  # [frames, (animals,) arms, N, 2]
    wanted = snakemake.params.points
    points = None if wanted is None else min(int(wanted), n)   # at most the skeleton's own points
    written = export(snakemake.input.skeleton, snakemake.params.fmt, snakemake.output[0], points=points)
    log.info("wrote %s (%s points per curve)", ", ".join(map(str, written)), points or "all")
