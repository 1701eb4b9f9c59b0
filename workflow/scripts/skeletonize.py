"""Skeletonize a case's video (sss.run.skeletonize_video) with its resolved parameters, and the
case's corrections (a file given as an input, or inline entries as a param) when it has some."""
import json
from pathlib import Path

from sss.io.skeleton_file import source_video
from sss.run import skeletonize_corrected, skeletonize_video
from sss.track.corrections import load_corrections
from sss.cases.config import log_to, skeleton_params

with log_to(snakemake.log[0]) as log:
    meta = snakemake.input.get("meta")
    suggested = json.loads(Path(meta).read_text())["skeletonize"] if meta else None
    params = skeleton_params(suggested, snakemake.params.overrides, meta and Path(meta).parent,
                             snakemake.params.search)
    video = source_video(snakemake.input.get("video") or meta)
    out = Path(snakemake.output.npz)
    corrections = load_corrections(snakemake.input.get("corrections") or snakemake.params.get("corrections"),
                                   origin=f"cases.{snakemake.wildcards.case}.corrections")
    log.info("skeletonizing %s with %s%s", video, params, f" and {corrections.entries()}" if corrections else "")
    if corrections:
        written = skeletonize_corrected(video, out.parent, params, corrections, progress=False,
                                        workers=snakemake.threads)
    else:
        written = skeletonize_video(video, out.parent, params, progress=False, workers=snakemake.threads)
    if written != out:
        written.replace(out)
    log.info("wrote %s", out)
