"""What only the Snakemake workflow uses: the config checks (:mod:`.config`), the paper's claims set
next to this run's numbers (:mod:`.claims`), and the agreement with the curves the paper's authors
drew over their recordings (:mod:`.drawn`, :mod:`.agreement`)."""
