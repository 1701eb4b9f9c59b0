"""Overlay video: the skeleton drawn on every frame (views side by side for two cameras)."""
from sss.io.skeleton_file import source_video
from sss.plots.overlay import write_overlay
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    inp = snakemake.input
    views = sorted(k[len("skeleton"):] for k in inp.keys() if k.startswith("skeleton"))
    opts = snakemake.params.overlay
    n = write_overlay([source_video(inp[f"source{v}"]) for v in views], [inp[f"skeleton{v}"] for v in views],
                      snakemake.output[0], max_frames=opts["max_frames"], scale=opts["scale"])
    log.info("wrote %s (%d frames)", snakemake.output[0], n)
