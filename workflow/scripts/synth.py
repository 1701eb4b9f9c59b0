"""Generate a synthetic case study (sss.synth.generate) into the rule's data directory."""
from pathlib import Path

from sss.synth import generate
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    src = snakemake.params.source
    outdir = Path(snakemake.output.meta).parent
    log.info("generating %s into %s (seed %s, n_frames %s, quick %s)", src["synth"], outdir,
             src["seed"], src["n_frames"], src["quick"])
    meta = generate(src["synth"], outdir, n_frames=src["n_frames"], seed=src["seed"], quick=src["quick"])
    log.info("done: %s frames", meta.get("n_frames"))
