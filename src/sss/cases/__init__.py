"""The cases of the Snakemake workflow, as a library (the rules in the top-level ``workflow/`` call it):
the config checks (:mod:`.config`), sample sheets and globs turned into cases (:mod:`.samples`), the
paper's claims set next to this run's numbers (:mod:`.claims`), and the agreement with the curves the
paper's authors drew over their recordings (:mod:`.drawn`, :mod:`.agreement`)."""
