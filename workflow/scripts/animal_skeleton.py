"""One animal of a several-animal run as a single body's skeleton.npz and frames.csv
(sss.io.animal_output.write_animal), so the figures and review sheets read it like any case."""
from pathlib import Path

from sss.io.animal_output import write_animal
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    out = Path(snakemake.output.npz)
    written = write_animal(snakemake.input.npz, snakemake.input.csv, snakemake.params.animal, out.parent)
    log.info("wrote animal %d to %s", snakemake.params.animal, written)
