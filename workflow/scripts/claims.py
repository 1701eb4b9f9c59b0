"""results/claims.md: each quantitative claim of the paper next to this run's number (sss.cases.claims)."""
from sss.cases.claims import write_claims
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    text = write_claims(dict(snakemake.input), snakemake.output[0])
    log.info("\n%s", text)
