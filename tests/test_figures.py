"""Every figure of sss.plots drawn on small data (two short synthetic videos skeletonized here, and
synthetic tables), then checked for what can be checked without eyes (issue 21):

- no two axes overlap (their bounding boxes, colour bars included), nor their labels, ticks and
  titles (their tight boxes);
- no empty horizontal band taller than ``MAX_BAND`` of the figure between its contents;
- no two entries of one legend drawn alike (colour, line style, marker, hatch), so a legend past
  ten entries does not repeat a colour;
- on a log axis, the lower limit and everything drawn (bars, bands) stay positive;
- kymographs and time series of a skeleton with flagged frames carry a "flagged" legend entry.
"""
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from sss.plots.figures import FIGURES  # noqa: E402
from sss.plots.palette import PALETTE, categorical  # noqa: E402
from sss.plots.paper import PAPER_FIGURES  # noqa: E402
from sss.plots.placement import placement_figure  # noqa: E402
from sss.plots.summary import summary_figure  # noqa: E402

MAX_BAND = 0.05          # the largest empty band, as a fraction of the figure's height
FLAGGED = (3, 4)         # frames marked flagged in the skeletons below


# -- data ----------------------------------------------------------------------------------------

def _video(path, frames, fps=10.0):
    from sss.synth.render import VideoWriter

    with VideoWriter(path, fps, frames[0].shape[::-1]) as writer:
        for f in frames:
            writer.write(f)
    return path


def _skeleton(tmp, name, shape, n_frames, **params):
    """Skeletonize a short synthetic video; frames FLAGGED marked flagged (npz and frames.csv)."""
    from sss.params import SkeletonParams
    from sss.run import skeletonize_video
    from sss.synth import shapes

    rng = np.random.default_rng(0)
    video = _video(tmp / f"{name}.mp4", [shapes.render(shape(2 * np.pi * i / 40), rng) for i in range(n_frames)])
    out = tmp / name
    npz = skeletonize_video(video, out, SkeletonParams(**params), progress=False, preview=False)
    with np.load(npz) as d:
        data = {k: d[k] for k in d.files}
    data["ok"][list(FLAGGED)] = False
    np.savez(npz, **data)
    frames = pd.read_csv(out / "frames.csv", dtype={"reason": object})
    frames.loc[frames["frame"].isin(FLAGGED), ["status", "reason"]] = ["flagged", "area_change"]
    frames.to_csv(out / "frames.csv", index=False)
    return {"skeleton": str(npz), "source": str(video), "frames": str(out / "frames.csv")}


@pytest.fixture(scope="module")
def cases(tmp_path_factory):
    from sss.synth import shapes

    tmp = tmp_path_factory.mktemp("figures")
    rng = np.random.default_rng(1)
    body = _skeleton(tmp, "body", shapes.s_shape, 10, n_points=200)
    star = _skeleton(tmp, "star", shapes.star, 8, arms=5, n_points=200)
    arms = 5
    block = 4
    pc = np.corrcoef(rng.normal(size=(arms * block, 30)))
    np.save(tmp / "pc.npy", pc)
    labels = [f"#{a + 1}" for a in range(arms)]
    pd.DataFrame(np.corrcoef(rng.normal(size=(arms, 30))), index=labels, columns=labels).to_csv(tmp / "ac.csv")
    pd.DataFrame({"frame": np.arange(8), "leading_arm": rng.integers(0, arms + 1, 8)}).to_csv(tmp / "lead.csv",
                                                                                            index=False)
    star.update(points=str(tmp / "pc.npy"), arms=str(tmp / "ac.csv"), leading=str(tmp / "lead.csv"))

    # the soft arm's analysis tables: an NMSE whose spread over the subsets exceeds its mean at
    # N_select = 10 and 20 (mean - std < 0: the error bars that ran to zero on the log axis)
    sizes = [1, 2, 5, 10, 20, 50]
    memory = pd.DataFrame([dict(n_select=str(s), trial=t, delay=n, mi_bits=0.9 * float(np.exp(-n / (1 + m))))
                           for s, m in zip(sizes + ["sensors"], sizes + [100]) for t in range(3) for n in range(8)])
    capacity = memory.groupby(["n_select", "trial"], as_index=False)["mi_bits"].sum().rename(
        columns={"mi_bits": "capacity"})
    capacity["capacity_corrected"] = capacity["capacity"] - 0.2
    spread = {10: [0.01, 0.02, 3.0], 20: [0.005, 0.01, 2.0]}
    nmse = pd.DataFrame([dict(n_select=str(s), trial=t, sensor=j,
                              nmse=spread.get(s, [1.0 / s] * 3)[t] / 10 * (1 + 0.1 * j))
                         for s in sizes for t in range(3) for j in range(10)]
                        + [dict(n_select="sensors", trial=0, sensor=j, nmse=0.01) for j in range(10)])
    steps = np.arange(60)
    rec = pd.DataFrame([dict(sensor=j, step=k, actual=np.sin(k / 5 + j), predicted=np.sin(k / 5 + j) + 0.1,
                             n_select=5) for j in range(10) for k in steps])
    analysis = {}
    for name, table in dict(memory=memory, capacity=capacity, nmse=nmse, reconstruction=rec).items():
        table.to_csv(tmp / f"{name}.csv", index=False)
        analysis[name] = str(tmp / f"{name}.csv")
    n = 10 * 11
    np.savez(tmp / "features.npz", u=rng.integers(0, 2, 10), sensors=rng.normal(size=(10, 10)),
             frame=np.arange(0, n, 11))
    arm = dict(body, features=str(tmp / "features.npz"), **analysis)

    # the two-camera arm
    t = np.arange(12)
    pts = np.stack([np.stack([np.linspace(0, 100, 30) + f, np.sin(np.linspace(0, 3, 30) + f / 4) * 20,
                              np.linspace(0, 10, 30)], -1) for f in t])
    ok = np.ones(12, bool)
    ok[list(FLAGGED)] = False
    np.savez(tmp / "stereo.npz", points=pts, ok=ok, frame=t, fps=np.float64(10))
    np.savez(tmp / "truth.npz", points=pts + 0.5)
    pd.DataFrame({"mean_error_px": rng.random(12), "curve_distance_px": rng.random(12)}).to_csv(tmp / "err.csv")
    stereo = {"stereo": str(tmp / "stereo.npz"), "truth": str(tmp / "truth.npz"), "error": str(tmp / "err.csv")}

    # drawn curves and the agreement table for the paper figures: the body's own curves, shifted
    from sss.io.skeleton_file import load_skeleton
    from sss.cases.drawn import save_drawn

    sk = load_skeleton(body["skeleton"])
    curves = [{"spine": c[0][::10] + 2.0} for c in sk["points"]]
    save_drawn(tmp / "drawn.npz", sk["frame"], curves, ["spine"])
    table = pd.DataFrame({"frame": sk["frame"], "arm": 1, "curve": "spine", "ours_ok": sk["ok"][:, 0],
                          "mean_ours_to_theirs_px": rng.random(len(sk["frame"])) * 3,
                          "mean_theirs_to_ours_px": rng.random(len(sk["frame"])) * 3,
                          "length_ratio": 1 + rng.normal(size=len(sk["frame"])) / 20})
    table.to_csv(tmp / "agreement.csv", index=False)
    paper = dict(body, drawn=str(tmp / "drawn.npz"), agreement=str(tmp / "agreement.csv"))
    return dict(body=body, star=star, arm=arm, stereo=stereo, paper=paper)


PARAMS = {"snapshots": 3, "memory": {"tau_state": 11}, "agreement": {}}
DRAWN = {"fig1": "star", "fig2a": "body", "fig2b": "star", "body": "body", "fig3": "arm", "fig4a": "arm",
         "fig4b": "arm", "3d": "stereo", "generic": "star", "kinematics": "body", "arms": "star",
         "agreement": "paper"}


def _placement_table():
    rows = []
    for k in range(1, 11):
        rows.append(dict(method="greedy", k=k, capacity_corrected=1 + 0.2 * k, nmse=1 / k,
                         positions=" ".join(f"{v:.2f}" for v in np.linspace(0.1, 0.9, k))))
        rows.append(dict(method="even", k=k, capacity_corrected=0.9 + 0.2 * k, nmse=1.2 / k,
                         positions=" ".join(f"{v:.2f}" for v in np.linspace(0, 1, k))))
        rows += [dict(method="random", k=k, capacity_corrected=0.8 + 0.2 * k + 0.1 * t, nmse=(1.5 + t) / k,
                      positions="0.5") for t in range(3)]
    rows.append(dict(method="sensors", k=10, capacity_corrected=2.5, nmse=np.nan, positions=""))
    return pd.DataFrame(rows)


def _summary_table(reasons=12):
    names = ["area_change", "tip_lost", "arms_share_tip", "touches_border", "short", "long", "jump",
             "no_body", "split", "loop", "basal_lost", "timeout", "extra_a", "extra_b"][:reasons]
    table = pd.DataFrame({"case": [f"video_{k}" for k in range(5)], "fraction_ok": np.linspace(0.5, 1, 5),
                          "ms_per_frame": np.linspace(5, 50, 5)})
    for k, n in enumerate(names):
        table[f"flag_{n}"] = (np.arange(5) + k) % 4
    return table


# -- checks --------------------------------------------------------------------------------------

def _boxes(fig):
    r = fig.canvas.get_renderer()
    return [(ax, ax.get_window_extent(r)) for ax in fig.axes if ax.get_visible()]


def overlapping_axes(fig):
    """Pairs of axes (titles) whose boxes overlap by more than a pixel each way."""
    boxes, out = _boxes(fig), []
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1:]:
            w = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
            h = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
            if w > 1 and h > 1:
                out.append((a.get_title() or a.get_label(), b.get_title() or b.get_label()))
    return out


def overlapping_labels(fig):
    """Pairs of panels (titles) whose boxes with labels, ticks, titles and legends overlap (a panel
    and its own colour bar excepted)."""
    r = fig.canvas.get_renderer()
    axes = [ax for ax in fig.axes if ax.get_visible() and not hasattr(ax, "_colorbar")]
    out = []
    for i, a in enumerate(axes):
        ba = a.get_tightbbox(r)
        for b in axes[i + 1:]:
            bb = b.get_tightbbox(r)
            if min(ba.x1, bb.x1) - max(ba.x0, bb.x0) > 2 and min(ba.y1, bb.y1) - max(ba.y0, bb.y0) > 2:
                out.append((a.get_title(), b.get_title()))
    return out


def largest_empty_band(fig):
    """Height, as a fraction of the figure, of the tallest horizontal band between the top and the
    bottom of the figure's contents that no axes (with its labels, title, legend) or title covers."""
    r = fig.canvas.get_renderer()
    spans = [ax.get_tightbbox(r) for ax in fig.axes if ax.get_visible()]
    spans += [t.get_window_extent(r) for t in fig.texts if t.get_text()]
    if fig._suptitle is not None and fig._suptitle.get_text():
        spans.append(fig._suptitle.get_window_extent(r))
    spans = sorted((b.y0, b.y1) for b in spans if b is not None)
    gap, reach = 0.0, spans[0][1]
    for y0, y1 in spans[1:]:
        gap = max(gap, y0 - reach)
        reach = max(reach, y1)
    return gap / fig.bbox.height


def _rgba(colour):
    c = np.asarray(colour, dtype=object if isinstance(colour, str) else float)
    if c.dtype == object:
        return tuple(np.round(to_rgba(colour), 3))
    if c.size == 0:
        return None
    return tuple(np.round(to_rgba(c[0] if c.ndim == 2 else c), 3))


def _style(handle):
    """(colour, line style, marker, hatch) of a legend handle."""
    from matplotlib.container import Container
    from matplotlib.lines import Line2D

    if isinstance(handle, Container):
        handle = next(c for c in handle.get_children() if c is not None)
    if isinstance(handle, Line2D):
        marker = handle.get_marker()
        face = _rgba(handle.get_markerfacecolor()) if marker not in (None, "None", "", " ") else None
        return str((_rgba(handle.get_color()), face)), str(handle.get_linestyle()), str(marker), "None"
    colour = (_rgba(handle.get_facecolor()), _rgba(handle.get_edgecolor()))
    return str(colour), str(handle.get_linestyle()), "None", str(handle.get_hatch())


def legend_repeats(fig):
    """Legends (by axes title) with two entries drawn alike, and those entries' labels."""
    out = []
    for legend in [ax.get_legend() for ax in fig.axes] + list(fig.legends):
        if legend is None:
            continue
        ax = legend.axes if legend.axes is not None else fig
        seen = {}
        for handle, text in zip(legend.legend_handles, legend.get_texts()):
            key = _style(handle)
            if key in seen:
                out.append((ax.get_title() if ax is not fig else "figure", seen[key], text.get_text()))
            seen[key] = text.get_text()
    return out


def _drawn_values(artist, axis):
    from matplotlib.collections import Collection
    from matplotlib.lines import Line2D

    j = 0 if axis == "x" else 1
    if isinstance(artist, Line2D):
        data = artist.get_xdata() if axis == "x" else artist.get_ydata()
        if artist.get_transform() != artist.axes.transData:   # axhline / axvline: axes coordinates
            return np.array([])
        return np.asarray(data, float)
    if isinstance(artist, Collection):
        if artist.get_transform() != artist.axes.transData:
            return np.array([])
        vals = [p.vertices[:, j] for p in artist.get_paths()]
        return np.concatenate(vals) if vals else np.array([])
    return np.array([])


def log_axis_problems(fig):
    """(axes title, axis, what) where a log axis has a lower limit <= 0 or draws values <= 0."""
    out = []
    for ax in fig.axes:
        for axis in ("x", "y"):
            if getattr(ax, f"get_{axis}scale")() != "log":
                continue
            lo = min(getattr(ax, f"get_{axis}lim")())
            if not lo > 0:
                out.append((ax.get_title(), axis, f"limit {lo}"))
            for artist in ax.lines + ax.collections:
                v = _drawn_values(artist, axis)
                v = v[np.isfinite(v)]
                if len(v) and v.min() <= 0:
                    out.append((ax.get_title(), axis, f"{type(artist).__name__} down to {v.min():g}"))
    return out


def has_flag_legend(fig):
    return any(any("flagged" in t.get_text() for t in ax.get_legend().get_texts())
               for ax in fig.axes if ax.get_legend() is not None)


def check(fig):
    fig.draw_without_rendering()
    assert not overlapping_axes(fig), overlapping_axes(fig)
    assert not overlapping_labels(fig), overlapping_labels(fig)
    band = largest_empty_band(fig)
    assert band < MAX_BAND, f"an empty band of {band:.0%} of the figure's height"
    assert not legend_repeats(fig), legend_repeats(fig)
    assert not log_axis_problems(fig), log_axis_problems(fig)


# -- tests ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", list(FIGURES) + list(PAPER_FIGURES))
def test_figure(cases, name):
    draw = FIGURES.get(name) or PAPER_FIGURES[name]
    fig = draw(cases[DRAWN[name]], PARAMS, f"test {name}")
    try:
        check(fig)
        if name in ("fig2a", "body", "generic", "kinematics", "arms", "3d"):
            assert has_flag_legend(fig), "flagged frames without a legend entry"
    finally:
        plt.close(fig)


def test_placement_figure(cases):
    gray = np.full((120, 200), 128, np.uint8)
    curve = np.stack([np.linspace(20, 180, 50), 60 + 20 * np.sin(np.linspace(0, 3, 50))], -1)
    fig = placement_figure(_placement_table(), gray, curve, "test", sensor_positions=np.linspace(0.05, 0.95, 10))
    try:
        check(fig)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("reasons", [3, 12, 14])
def test_summary_figure(reasons):
    fig = summary_figure(_summary_table(reasons))
    try:
        check(fig)
    finally:
        plt.close(fig)


def test_palette_does_not_repeat():
    styles = [json.dumps(s, sort_keys=True) for s in categorical(3 * len(PALETTE))]
    assert len(set(styles)) == len(styles)
    assert len(set(PALETTE)) == len(PALETTE) and PALETTE[:10] == tuple(matplotlib.colors.to_hex(c)
                                                                         for c in plt.get_cmap("tab10").colors)


def test_checks_catch_the_old_defects():
    """The checks fail on what issue 21 found: a blank band under a short image row, an error bar
    below zero on a log axis, and a 10-colour cycle past ten legend entries."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 8), constrained_layout=True)
    axes[0].imshow(np.zeros((10, 200)))
    axes[1].plot([1, 2], [1, 2])
    fig.draw_without_rendering()
    assert largest_empty_band(fig) > MAX_BAND
    plt.close(fig)
    fig, ax = plt.subplots()
    ax.errorbar([1, 10], [0.1, 0.2], yerr=[0.3, 0.1])
    ax.set_yscale("log")
    for k in range(12):
        ax.plot([1, 2], [k + 1, k + 2], label=str(k))
    ax.legend()
    fig.draw_without_rendering()
    assert log_axis_problems(fig) and len(legend_repeats(fig)) == 2
    plt.close(fig)
