"""Table 1 of all cases: one CSV and a Markdown rendering."""
import pandas as pd

from sss.cases.config import log_to
from sss.cases.markdown import markdown_table

with log_to(snakemake.log[0]) as log:
    table = pd.concat([pd.read_csv(p) for p in snakemake.input], ignore_index=True)
    table.to_csv(snakemake.output.csv, index=False)
    with open(snakemake.output.md, "w") as f:
        f.write("# Table 1 (measured): this pipeline against scikit-image skeletonize + skan\n\n"
                "Error: distance (px) from the extracted curve to the true centreline, tip region "
                "(2 tip radii) excluded; coverage: extracted / true length; frames/s: from the per-frame "
                "time without decoding, segmentation included (this pipeline: frames.csv `ms`; the baseline: "
                "segmentation + skeletonize + skan on the same decoded frames).\n\n" + markdown_table(table) + "\n")
    log.info("\n%s", table.to_string())
