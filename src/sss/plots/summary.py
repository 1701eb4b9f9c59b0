"""The summary figure of many videos (results/figures/summary.png, workflow/scripts/summary.py):
one bar per video of fraction ok, flagged frame/arms by reason (stacked, one style per reason from
:func:`sss.plots.palette.categorical`: no two reasons alike), and ms per frame."""
from __future__ import annotations

import numpy as np
import pandas as pd

from .layout import finish, new_figure
from .palette import categorical


def summary_figure(table: pd.DataFrame):
    """Three panels, one bar per video: fraction ok, flagged rows by reason (stacked), ms per frame.

    ``table``: results/summary.csv (columns case, fraction_ok, ms_per_frame, flag_<reason>)."""
    flags = [c for c in table.columns if c.startswith("flag_")]
    y = np.arange(len(table))
    legend_rows = -(-len(flags) // 6)
    fig, grid = new_figure(13, [1.0 + 0.35 * len(table) + 0.18 * legend_rows], 3)
    axes = [fig.add_subplot(grid[0, 0])]
    axes += [fig.add_subplot(grid[0, k], sharey=axes[0]) for k in (1, 2)]
    axes[0].barh(y, table["fraction_ok"], color="tab:green")
    axes[0].set(xlim=(0, 1), xlabel="fraction of frame/arms ok", yticks=y, yticklabels=table["case"],
                title="quality")
    left = np.zeros(len(table))
    for flag, style in zip(flags, categorical(len(flags))):
        axes[1].barh(y, table[flag], left=left, label=flag[len("flag_"):], color=style["color"],
                     hatch=style["hatch"] or None, edgecolor="white" if not style["hatch"] else "0.2", lw=0.3)
        left += table[flag].to_numpy()
    axes[1].set(xlabel="flagged frame/arms (count)", title="flags by reason")
    if flags:
        handles, labels = axes[1].get_legend_handles_labels()
        fig.legend(handles, labels, fontsize=6, loc="outside lower center", ncol=6, frameon=False,
                   title="flag reasons", title_fontsize=7)
    else:
        axes[1].text(0.5, 0.5, "no flagged frames", transform=axes[1].transAxes, ha="center", va="center")
    axes[2].barh(y, table["ms_per_frame"], color="tab:blue")
    axes[2].set(xlabel="ms per frame (solve, decoding excluded)", title="speed")
    for ax in axes[1:]:
        ax.tick_params(labelleft=False)
    axes[0].invert_yaxis()
    return finish(fig, grid, f"summary of {len(table)} video(s)")
