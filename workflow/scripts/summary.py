"""results/summary.csv: one row per video (case and camera view) from its frames.csv, and the summary
figure (fraction ok, flagged frame/arms by reason, ms per frame, at a glance)."""
import numpy as np
import pandas as pd

from sss.plots.layout import save
from sss.plots.summary import summary_figure
from sss.cases.config import log_to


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


with log_to(snakemake.log[0]) as log:
    tables = {name: pd.read_csv(path) for name, path in snakemake.input.items()}
    table = summary_table(tables, snakemake.params.videos)
    table.to_csv(snakemake.output.csv, index=False)
    save(summary_figure(table), list(snakemake.output.figures))
    log.info("\n%s", table.to_string())
