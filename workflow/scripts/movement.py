"""Movement analysis of a multi-arm body (Fig. 2B): arm speed correlations, point speed correlations,
leading arm over time (sss.analysis.movement). Flagged arms count as missing (NaN)."""
import numpy as np
import pandas as pd

from sss.analysis import arm_speed_correlation, leading_arm, point_correlation_blocks
from sss.io.skeleton_file import load_skeleton
from sss.cases.config import log_to

with log_to(snakemake.log[0]) as log:
    sk = load_skeleton(snakemake.input.skeleton)
    points = np.where(sk["ok"][:, :, None, None], sk["points"], np.nan)
    arms = points.shape[1]
    labels = [f"arm{a + 1}" for a in range(arms)]
    corr = arm_speed_correlation(points, sk["basal"])
    pd.DataFrame(corr, index=labels, columns=labels).rename_axis("arm").to_csv(snakemake.output.arms)
    np.save(snakemake.output.points, point_correlation_blocks(points, sk["basal"], n_points=20))
    lead = leading_arm(points, sk["basal"])
    pd.DataFrame({"frame": sk["frame"], "leading_arm": lead + 1}).to_csv(snakemake.output.leading, index=False)
    log.info("arm speed correlation:\n%s", np.round(corr, 3))
