"""results/claims.md: each quantitative claim of the paper next to this run's number, from the tables.

Every number here is computed from the CSV tables the workflow writes (capacity.csv, nmse.csv,
arm_speed_correlation.csv, leading_arm.csv, table1.csv, error.csv, placement.csv); nothing is typed
in by hand.
A claim whose table is absent (its case is not in the config) is listed as "not run".
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

from .markdown import markdown_table

SENSORS = "sensors"


def _by_size(df: pd.DataFrame, column: str):
    """(sizes [k] int, mean [k], sensor value or nan) of a table with an n_select column."""
    df = df.astype({"n_select": str})
    sensors = df.loc[df["n_select"] == SENSORS, column]
    skel = df[df["n_select"] != SENSORS].astype({"n_select": int})
    mean = skel.groupby("n_select")[column].mean().sort_index()
    return mean.index.to_numpy(), mean.to_numpy(), float(sensors.mean()) if len(sensors) else np.nan


def _at(sizes, values, n):
    hit = np.flatnonzero(sizes == n)
    return float(values[hit[0]]) if hit.size else np.nan


def memory_claims(capacity_csv, nmse_csv) -> list[dict]:
    """Fig. 4 claims: capacity rises with N_select, matches the sensors near 10, saturates near 100;
    summed NMSE saturates near 100."""
    cap = pd.read_csv(capacity_csv, dtype={"n_select": str})
    sizes, c, c_sensor = _by_size(cap, "capacity_corrected")
    rho = spearmanr(sizes, c).statistic if len(sizes) > 2 else np.nan
    above = sizes[c >= c_sensor]
    cross = int(above[0]) if above.size else None
    c100, cmax = _at(sizes, c, 100), float(np.max(c))
    out = [
        dict(claim="memory capacity rises monotonically with N_select (Fig. 4A)",
             paper="monotone increase",
             run=f"Spearman rho = {rho:.3f}; C = {c[0]:.2f} bits at N_select = {sizes[0]}, "
                 f"{c[-1]:.2f} at {sizes[-1]}", holds=bool(rho > 0.8)),
        dict(claim="N_select = 10 skeleton nodes match the 10 bend sensors (Fig. 4A)",
             paper="comparable at N_select = 10",
             run=f"sensors C = {c_sensor:.2f} bits, C(10) = {_at(sizes, c, 10):.2f}; skeleton first "
                 f"reaches the sensors at N_select = {cross}",
             holds=bool(cross is not None and 5 <= cross <= 20)),
        dict(claim="capacity saturates near N_select = 100 (Fig. 4A)", paper="saturation at ~10^2",
             run=f"C(100) / max C = {c100 / cmax:.3f} (max {cmax:.2f} bits)",
             holds=bool(np.isfinite(c100) and c100 >= 0.9 * cmax)),
    ]
    nm = pd.read_csv(nmse_csv, dtype={"n_select": str})
    if len(nm):
        summed = nm.groupby(["n_select", "trial"], as_index=False)["nmse"].sum()
        sizes, e, _ = _by_size(summed, "nmse")
        e100, e_first, e_min = _at(sizes, e, 100), float(e[0]), float(np.min(e))
        done = (e_first - e100) / (e_first - e_min) if e_first > e_min else np.nan
        out.append(dict(claim="summed NMSE of the 10 sensors saturates near N_select = 100 (Fig. 4B)",
                        paper="saturation at ~10^2",
                        run=f"sum NMSE = {e_first:.2f} at N_select = {sizes[0]}, {e100:.2f} at 100, "
                            f"min {e_min:.2f}; {done:.1%} of the drop reached at 100",
                        holds=bool(np.isfinite(done) and done >= 0.9)))
    return out


def placement_claims(placement_csv) -> list[dict]:
    """Sensor placement (issue 13, beyond the paper): how many greedy-placed and how many evenly spaced
    skeleton sensors reach the capacity of the actual bend sensors (sss.analysis.placement)."""
    from ..analysis.placement import sensors_matched, surrogate_rank_correlation

    t = pd.read_csv(placement_csv)
    m = sensors_matched(t)
    if not m["n_sensors"]:
        return []
    rho = surrogate_rank_correlation(t)["within_k_mean"]
    k_max = int(t["k"].max())
    count = lambda k: f"{k}" if k is not None else f"no k <= {k_max}"       # noqa: E731
    return [dict(claim=f"placement: greedy-placed skeleton sensors match the {m['n_sensors']} bend sensors' "
                       f"capacity with no more positions than evenly spaced ones (issue 13)",
                 paper="beyond the paper (it draws random subsets)",
                 run=f"sensors C = {m['sensors']:.2f} bits; reached by {count(m['greedy'])} greedy-placed and "
                     f"{count(m['even'])} evenly spaced positions; surrogate vs exact rank correlation "
                     f"{rho:.2f} (within k)",
                 holds=bool(m["greedy"] is not None and (m["even"] is None or m["greedy"] <= m["even"])))]


def movement_claims(arms_csv, leading_csv, expected_switch=500, tolerance=100) -> list[dict]:
    """Fig. 2B claims: arms #1/#3 and #2/#4 speed-correlated; leading arm #2 then #3 from ~frame 500."""
    corr = pd.read_csv(arms_csv, index_col=0).to_numpy()
    n = len(corr)
    pairs = [(0, 2), (1, 3)]
    others = [corr[i, j] for i in range(n) for j in range(i + 1, n) if (i, j) not in pairs]
    r13, r24 = corr[0, 2], corr[1, 3]
    out = [dict(claim="brittle star: speeds of arms #1/#3 and #2/#4 positively correlated (Fig. 2B)",
                paper="positive correlation in both pairs",
                run=f"r(1,3) = {r13:.3f}, r(2,4) = {r24:.3f}; other pairs mean {np.mean(others):.3f}",
                holds=bool(r13 > 0 and r24 > 0))]
    lead = pd.read_csv(leading_csv)
    lead = lead[lead["leading_arm"] > 0]
    f, a = lead["frame"].to_numpy(), lead["leading_arm"].to_numpy()
    if len(f) > 2:
        # switch frame: where "arm 2 before, arm 3 after" agrees best with the series
        agree = [(np.sum(a[:k] == 2) + np.sum(a[k:] == 3)) / len(a) for k in range(1, len(a))]
        k = int(np.argmax(agree)) + 1
        switch = int(f[k])
        before = int(pd.Series(a[:k]).mode()[0])
        after = int(pd.Series(a[k:]).mode()[0])
        out.append(dict(claim="brittle star: leading arm #2 until about frame 500, then #3 (Fig. 2B)",
                        paper="#2 -> #3 near frame 500",
                        run=f"most frequent leader #{before} before, #{after} after; best switch at frame "
                            f"{switch} ({max(agree):.1%} of moving frames agree)",
                        holds=bool(before == 2 and after == 3 and abs(switch - expected_switch) <= tolerance)))
    return out


def table1_claims(table1_csv) -> list[dict]:
    """Table 1: the pipeline against scikit-image + skan, per case."""
    t = pd.read_csv(table1_csv)
    out = []
    for case, rows in t.groupby("case", sort=False):
        ours = rows[rows["method"].str.startswith("Soft")].iloc[0]
        base = rows[~rows["method"].str.startswith("Soft")]
        if base.empty:
            run, holds = f"this pipeline {ours.mean_error_px:.3f} px (baseline not run)", None
        else:
            b = base.iloc[0]
            run = (f"mean error {ours.mean_error_px:.3f} px vs {b.mean_error_px:.3f} px, coverage "
                   f"{ours.length_coverage:.3f} vs {b.length_coverage:.3f}, {ours.frames_per_s:.0f} vs "
                   f"{b.frames_per_s:.0f} frames/s")
            holds = bool(ours.mean_error_px < b.mean_error_px)
        out.append(dict(claim=f"{case}: more accurate than the thinning baseline (Table 1)",
                        paper="FMM skeleton, start points on the first frame only", run=run, holds=holds))
    return out


def stereo_claims(error_csv) -> list[dict]:
    e = pd.read_csv(error_csv)
    ok = e[e["ok"]]
    near = ok["curve_distance_px"].mean() if "curve_distance_px" in ok else np.nan
    return [dict(claim="two-camera arm: 3D skeleton within 1 px of the truth (appendix, issue 6)",
                 paper="3D reconstruction from two views",
                 run=f"mean 3D error {ok['mean_error_px'].mean():.3f} px point to point, {near:.3f} px to the "
                     f"truth curve, over {len(ok)} of {len(e)} frames",
                 holds=bool(len(ok) and ok["mean_error_px"].mean() <= 1.0))]


def collect(tables: dict) -> pd.DataFrame:
    """All claims from the table paths in ``tables`` (keys as the workflow names them:
    ``capacity_<case>``, ``nmse_<case>``, ``arms_<case>``, ``leading_<case>``, ``table1``,
    ``stereo_<case>``)."""
    rows = []
    for key, path in tables.items():
        kind, _, case = key.partition("_")
        if kind == "capacity":
            rows += [dict(case=case, **r) for r in memory_claims(path, tables[f"nmse_{case}"])]
        elif kind == "placement":
            rows += [dict(case=case, **r) for r in placement_claims(path)]
        elif kind == "arms":
            rows += [dict(case=case, **r) for r in movement_claims(path, tables[f"leading_{case}"])]
        elif kind == "table1":
            rows += [dict(case="table1", **r) for r in table1_claims(path)]
        elif kind == "stereo":
            rows += [dict(case=case, **r) for r in stereo_claims(path)]
        elif kind == "agreement":
            from .agreement import agreement_claims

            rows += [dict(case=case, **r) for r in agreement_claims(case, path)]
    df = pd.DataFrame(rows, columns=["case", "claim", "paper", "run", "holds"])
    df["holds"] = df["holds"].map({True: "yes", False: "NO", None: "n/a"})
    return df


def write_claims(tables: dict, out) -> str:
    """Write results/claims.md from the tables; returns the text."""
    df = collect(tables)
    text = ("# Claims of the paper against this run\n\n"
            "Written by the workflow (rule `claims`, `sss.cases.claims`) from the tables in results/; "
            "regenerate with `snakemake --cores 2`. 'holds' applies the test stated in sss/claims.py "
            "(e.g. saturation: C(100) >= 90% of the largest capacity).\n\n"
            + (markdown_table(df) if len(df) else "No claim tables in this configuration.") + "\n")
    Path(out).write_text(text)
    return text
