"""results/summary.csv: one row per video (case and camera view) from its frames.csv, and the summary
figure (fraction ok, flagged frame/arms by reason, ms per frame, at a glance)."""
import numpy as np
import pandas as pd

from sss.plots.figures import plt, save
from sss.workflow.config import log_to


def reason_counts(frames: pd.DataFrame) -> pd.Series:
    """Flagged frame/arm rows per reason (a row may have several reasons, joined by ';'; a reason's
    detail in parentheses is dropped)."""
    reasons = frames["reason"].dropna().astype(str).str.split(";").explode().str.split(" (", regex=False).str[0]
    return reasons[reasons.str.len() > 0].value_counts()


def summary_row(name: str, video: str, frames: pd.DataFrame) -> dict:
    """frames, arms, fraction ok, median length of ok curves, mean ms per frame, and flag_<reason>."""
    ok = frames["status"] == "ok"
    per_frame_ms = frames.groupby("frame")["ms"].first()
    row = {"case": name, "video": video, "frames": int(frames["frame"].nunique()),
           "arms": int(frames["arm"].nunique()) if len(frames) else 0,
           "fraction_ok": float(ok.mean()) if len(frames) else np.nan,
           "median_length_px": float(frames.loc[ok, "length_px"].median()) if ok.any() else np.nan,
           "ms_per_frame": float(per_frame_ms.mean()) if len(per_frame_ms) else np.nan}
    row.update({f"flag_{reason}": int(n) for reason, n in reason_counts(frames).items()})
    return row


def summary_table(tables: dict, videos: dict) -> pd.DataFrame:
    """One row per entry of ``tables`` ({name: frames.csv DataFrame}); missing flag counts are 0."""
    table = pd.DataFrame([summary_row(name, videos.get(name, ""), t) for name, t in tables.items()])
    flags = sorted(c for c in table.columns if c.startswith("flag_"))
    table[flags] = table[flags].fillna(0).astype(int)
    return table[[c for c in table.columns if not c.startswith("flag_")] + flags]


def summary_figure(table: pd.DataFrame):
    """Three panels, one bar per video: fraction ok, flagged rows by reason (stacked), ms per frame."""
    flags = [c for c in table.columns if c.startswith("flag_")]
    y = np.arange(len(table))
    fig, axes = plt.subplots(1, 3, figsize=(13, 1.5 + 0.35 * len(table)), sharey=True, constrained_layout=True)
    axes[0].barh(y, table["fraction_ok"], color="tab:green")
    axes[0].set(xlim=(0, 1), xlabel="fraction of frame/arms ok", yticks=y, yticklabels=table["case"],
                title="quality")
    left = np.zeros(len(table))
    for flag in flags:
        axes[1].barh(y, table[flag], left=left, label=flag[len("flag_"):])
        left += table[flag].to_numpy()
    axes[1].set(xlabel="flagged frame/arms (count)", title="flags by reason")
    if flags:
        axes[1].legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.25), ncol=4, frameon=False)
    else:
        axes[1].text(0.5, 0.5, "no flagged frames", transform=axes[1].transAxes, ha="center", va="center")
    axes[2].barh(y, table["ms_per_frame"], color="tab:blue")
    axes[2].set(xlabel="ms per frame (solve, decoding excluded)", title="speed")
    axes[0].invert_yaxis()
    fig.suptitle(f"summary of {len(table)} video(s)")
    return fig


with log_to(snakemake.log[0]) as log:
    tables = {name: pd.read_csv(path) for name, path in snakemake.input.items()}
    table = summary_table(tables, snakemake.params.videos)
    table.to_csv(snakemake.output.csv, index=False)
    save(summary_figure(table), list(snakemake.output.figures))
    log.info("\n%s", table.to_string())
