"""The review sheets of a case's skeleton (sss.review.review) into results/<case>/review<view>/."""
from pathlib import Path

from sss.io.skeleton_file import source_video
from sss.review import review
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    video = source_video(snakemake.input.get("video") or snakemake.input.get("meta"))
    index = review(Path(snakemake.input.skeleton).parent, snakemake.output[0], snakemake.params.limit, video)
    log.info("wrote %s", index)
