"""One figure of one case (sss.plots.figures.FIGURES[fig]) saved in every configured format."""
from sss.plots.figures import FIGURES, save
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    fig = FIGURES[snakemake.wildcards.fig](dict(snakemake.input), dict(snakemake.params), snakemake.wildcards.case)
    save(fig, list(snakemake.output))
    log.info("wrote %s", ", ".join(snakemake.output))
