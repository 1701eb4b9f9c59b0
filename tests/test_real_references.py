"""Real recordings against reference frames whose ends and lengths were read off zoomed images by eye
(tests/data/real_references.csv, how: tests/data/real_references.md), never from sss's output.

Each reference frame is skeletonized on a short excerpt that ends with it (LEAD frames before it, so
the tracker has a history), with the defaults (``threshold: auto`` chooses the segmentation), except
the paper's GIF, which gets its config entry, and the dish's larvae, each inside its include
rectangle (tests/data/dish_larvae.yaml; all three at once: tests/test_animals.py).
A reference frame must be either flagged or right: both ends within END_TOLERANCE x its reading
uncertainty of the reference ends, and the length within 10 %. No frame reported ok may have its
tail cut off (a curve shorter than 85 % of the reference), and enough reference frames must be ok
that the test cannot pass by flagging everything.

The GPL trackter/ files (and the others) are read from ../shared/realdata, never copied here.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from sss.errors import InputError
from sss.params import SkeletonParams
from sss.run import skeletonize_video

REAL = Path(__file__).resolve().parents[2] / "shared" / "realdata"
REFERENCES = pd.read_csv(Path(__file__).parent / "data" / "real_references.csv")

#: the settings per recording: the defaults, but for the paper's GIF and the dish's larvae
DEAD_TROUT_ROI = [0, 130, 480, 225]
DISH_LARVAE = yaml.safe_load((Path(__file__).parent / "data" / "dish_larvae.yaml").read_text())
SETTINGS = {
    "zebrafish_larva": {},
    **{f"zebrafish_dish/{name}": entry for name, entry in DISH_LARVAE.items()},
    "trackter/trout.avi": {},
    "trackter/sunfish_pect.avi": {},
    "tierpsy/test.avi": {},
    "wormtracer/WT_grayscale.avi": {},
    # as config/config.yaml's paper_dead_trout: the tank, the drawn green line inpainted, the cylinder out
    "inoue/dead_trout.gif": dict(roi=DEAD_TROUT_ROI, remove_colour={"lower": [40, 80, 60], "upper": [85, 255, 255]},
                                 exclude=[[0, 0, 125, 225]], polarity="dark"),
}
#: recordings whose head is told apart by eye (fish): the curve must start there (sss: the thicker end)
HEAD_KNOWN = {"zebrafish_larva", "trackter/trout.avi", "trackter/sunfish_pect.avi", "inoue/dead_trout.gif",
              *(f"zebrafish_dish/{name}" for name in DISH_LARVAE)}
#: the fraction of the reference frames that must be reported ok
MIN_OK = {"zebrafish_larva": 0.8, "trackter/trout.avi": 0.8, "trackter/sunfish_pect.avi": 0.4,
          "tierpsy/test.avi": 0.6, "wormtracer/WT_grayscale.avi": 0.6, "inoue/dead_trout.gif": 0.8,
          **{f"zebrafish_dish/{name}": 0.8 for name in DISH_LARVAE}}
LEAD = 8
#: an end may be off by the reading's uncertainty plus as much again for where a threshold puts the
#: body's blurred edge (1-3 px of grey ramp on these recordings)
END_TOLERANCE = 2.0
LENGTH_TOLERANCE = 0.10
CUT_TAIL = 0.85

#: frames where sss is wrong although the frame is reported ok (findings, see the report of issue 9)
FINDINGS = {
    ("trackter/sunfish_pect.avi", 0): "the head end slides 10 px down the blunt nose's rim, off the midline "
                                      "(flagged before the seventeenth session: its start stalled)",
    ("trackter/sunfish_pect.avi", 30): "the head end slides 12 px down the blunt nose's rim, off the midline",
    ("trackter/sunfish_pect.avi", 60): "the head end slides 12 px down the blunt nose's rim, off the midline",
    ("trackter/sunfish_pect.avi", 119): "the head end slides 12 px down the blunt nose's rim, off the midline",
    ("inoue/dead_trout.gif", 88): "ok, but the grey caudal fin beyond the inpainted line is not reached (tail 26 px "
                                  "short; the lenient check, which now runs on hysteresis masks too, does not reach the fin "
                                  "across the inpainted gap on this excerpt)",
    ("inoue/dead_trout.gif", 132): "the head end sits 8 px off the snout, on the side of the blunt head",
    # the larvae's faint tail tips are traced against the floor (faint_ends); on these excerpts not right
    ("zebrafish_dish/larva1", 0): "a one-frame excerpt: the adaptive mask's tail end hooks into a grain blob "
                                  "(tail 20 px off; 9 px when the whole video is tracked, benchmarks/check_dish.py)",
    ("zebrafish_dish/larva3", 48): "where the tail's faint tip turns right, a straight faint streak runs on upwards; "
                                   "the trace takes the streak (tail 15 px off, length +10 %)",
}

pytestmark = pytest.mark.skipif(not REAL.exists(), reason="../shared/realdata (the real recordings, "
                                "trackter/ under GPL) is not beside the checkout")


def source_of(recording: str) -> Path:
    """The file or folder of a recording (one larva of the dish: the dish's folder)."""
    return REAL / ("zebrafish_dish" if recording.startswith("zebrafish_dish/") else recording)


def reference_rows(recording: str) -> pd.DataFrame:
    return REFERENCES[REFERENCES.recording == recording]


def other_lobe(how: str) -> np.ndarray | None:
    """The tip [x, y] of a forked caudal fin's other lobe, when the reference names one."""
    match = re.search(r"other lobe (\d+(?:\.\d+)?) (\d+(?:\.\d+)?)", how)
    return None if match is None else np.array([float(match[1]), float(match[2])])


def frame_offset(settings: dict) -> np.ndarray:
    """(x, y) of the region of interest's corner: sss's coordinates + this = the frame's."""
    roi = settings.get("roi")
    return np.zeros(2) if roi is None else np.array(roi[:2], float)


def skeletonize_reference_frame(recording: str, frame: int, outdir: Path, settings: dict | None = None):
    """(ok, reasons, curve [N, 2] in frame pixels (x, y), basal end first) of one reference frame,
    tracked on the LEAD frames before it, with ``settings`` (SkeletonParams keys; None: SETTINGS')."""
    settings = SETTINGS[recording] if settings is None else settings
    params = SkeletonParams(**settings, frames=(max(0, frame - LEAD), frame + 1))
    data = np.load(skeletonize_video(source_of(recording), outdir, params, progress=False, preview=False))
    k = int(np.nonzero(data["frame"] == frame)[0][0])
    table = pd.read_csv(outdir / "frames.csv", keep_default_na=False)
    reason = str(table.loc[table.frame == frame, "reason"].iloc[0])
    return bool(data["ok"][k, 0]), reason, data["points"][k, 0].astype(float) + frame_offset(settings)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """recording -> {frame: (ok, reasons, curve)}, computed once for the module."""
    cache: dict[str, dict] = {}

    def get(recording):
        if recording not in cache:
            base = tmp_path_factory.mktemp(Path(recording).stem)
            cache[recording] = {int(r.frame): skeletonize_reference_frame(recording, int(r.frame), base / str(r.frame))
                                for r in reference_rows(recording).itertuples()}
        return cache[recording]
    return get


def curve_length(curve: np.ndarray) -> float:
    return float(np.hypot(*np.diff(curve, axis=0).T).sum())


def end_errors(curve, row, head_known: bool):
    """(head error, tail error) px of the curve's ends; the tail may be either lobe tip of a forked
    fin; either orientation unless the head is known."""
    head, tail, lobe = np.array([row.head_x, row.head_y]), np.array([row.tail_x, row.tail_y]), other_lobe(row.how)

    def errors(first, last):
        to_tail = np.hypot(*(last - tail))
        if lobe is not None:
            to_tail = min(to_tail, np.hypot(*(last - lobe)))
        return float(np.hypot(*(first - head))), float(to_tail)

    straight = errors(curve[0], curve[-1])
    if head_known:
        return straight
    return min(straight, errors(curve[-1], curve[0]), key=max)


def reference_cases(references: pd.DataFrame, findings: dict, name=lambda recording: Path(recording).stem):
    """(recording, frame) per reference row, a strict xfail where ``findings`` says what goes wrong."""
    for row in references.itertuples():
        finding = findings.get((row.recording, int(row.frame)))
        marks = [pytest.mark.xfail(strict=True, reason=finding)] if finding else []
        yield pytest.param(row.recording, int(row.frame), id=f"{name(row.recording)}-{row.frame}", marks=marks)


def assert_right(curve, row, head_known: bool) -> None:
    """An ok ``curve``: both ends within END_TOLERANCE x the reading's uncertainty of the reference
    ``row``'s ends, its length within LENGTH_TOLERANCE of the reference length."""
    head_error, tail_error = end_errors(curve, row, head_known)
    tolerance = END_TOLERANCE * row.uncertainty_px
    assert head_error <= tolerance and tail_error <= tolerance, \
        f"ok frame {row.frame}: head end {head_error:.1f} px, tail end {tail_error:.1f} px from the reference " \
        f"(> {tolerance:g})"
    ratio = curve_length(curve) / row.length_px
    assert abs(ratio - 1) <= LENGTH_TOLERANCE, f"ok frame {row.frame}: length {ratio:.3f} of the reference"


@pytest.mark.parametrize("recording, frame", list(reference_cases(REFERENCES, FINDINGS)))
def test_reference_frame_is_flagged_or_right(results, recording, frame):
    ok, reasons, curve = results(recording)[frame]
    if not ok:
        return  # flagged: sss says it does not know, which is allowed
    row = next(r for r in reference_rows(recording).itertuples() if r.frame == frame)
    assert_right(curve, row, recording in HEAD_KNOWN)


#: recordings with an ok reference frame whose tail is cut off (findings)
CUT_FINDINGS = {"inoue/dead_trout.gif": "frame 88 is ok at 85.0 % of the reference: the grey caudal fin is not reached"}


@pytest.mark.parametrize("recording", [pytest.param(r, marks=[pytest.mark.xfail(strict=True, reason=CUT_FINDINGS[r])]
                                                    if r in CUT_FINDINGS else []) for r in SETTINGS])
def test_no_ok_reference_frame_has_its_tail_cut_off(results, recording):
    short = {}
    for row in reference_rows(recording).itertuples():
        ok, _, curve = results(recording)[int(row.frame)]
        if ok and curve_length(curve) < CUT_TAIL * row.length_px:
            short[int(row.frame)] = round(curve_length(curve) / row.length_px, 3)
    assert not short, f"ok frames shorter than {CUT_TAIL:.0%} of the reference (frame: length ratio): {short}"


@pytest.mark.parametrize("recording", list(SETTINGS))
def test_enough_reference_frames_are_ok(results, recording):
    ok = [v[0] for v in results(recording).values()]
    assert np.mean(ok) >= MIN_OK[recording], \
        f"{sum(ok)} of {len(ok)} reference frames ok; flags: {[v[1] for v in results(recording).values() if not v[0]]}"


#: the dish's reference frames that the run with no options reports ok but wrong (findings)
DISH_FINDINGS = {("larva2", 97): "the tail traced against the floor hooks 8 px up into the grain past its tip "
                                 "(tail end 8.03 px from the reference, tolerance 8)",
                 ("larva3", 48): FINDINGS[("zebrafish_dish/larva3", 48)]}


def test_the_dish_with_no_options_finds_its_three_larvae_each_right_on_its_reference_frames(tmp_path):
    # animals: auto (the default) counts them on frames spread over the recording; each larva of the
    # references is the animal whose curve lies in its include rectangle on that frame
    npz = skeletonize_video(REAL / "zebrafish_dish", tmp_path, SkeletonParams(), progress=False, preview=False)
    with np.load(npz) as data:
        points, ok, index = data["points"][:, :, 0].astype(float), data["ok"][:, :, 0], data["frame"]
    assert points.shape[1] == 3 and ok.mean() >= 0.95
    checked, wrong = 0, {}
    for name, entry in DISH_LARVAE.items():
        x, y, w, h = entry["include"][0]
        for row in reference_rows(f"zebrafish_dish/{name}").itertuples():
            k = int(np.nonzero(index == row.frame)[0][0])
            inside = [a for a in range(3) if np.isfinite(points[k, a]).all() and
                      ((points[k, a] >= (x, y)) & (points[k, a] <= (x + w, y + h))).all()]
            assert len(inside) == 1, f"{name}, frame {row.frame}: animals {inside} in its rectangle"
            if ok[k, inside[0]]:
                try:
                    assert_right(points[k, inside[0]], row, head_known=True)
                except AssertionError as error:
                    wrong[(name, int(row.frame))] = str(error).splitlines()[0]
                checked += 1
    assert checked >= 12  # of the 15 reference frames
    assert set(wrong) == set(DISH_FINDINGS), wrong  # a finding that no longer holds is taken out here


def test_references_are_self_consistent():
    """The table itself: the midline runs from head to tail and its length is the one written."""
    for row in REFERENCES.itertuples():
        points = np.array([[float(v) for v in p.split()] for p in row.midline.split(";")])
        assert np.allclose(points[0], [row.head_x, row.head_y]) and np.allclose(points[-1], [row.tail_x, row.tail_y])
        assert abs(curve_length(points) - row.length_px) < 0.1
        assert 6 <= len(points) <= 16 and row.uncertainty_px > 0


def test_the_chambers_with_no_options_say_the_six_larvae_counted_on_the_floor_seen_through_them(tmp_path, caplog):
    # drosophila_chambers: six larvae, one per chamber drawn on the background (SOURCES.md). The
    # frames' count is not certain (the chambers' outlines, segmented with the larvae, come and go in
    # pieces); on the floor seen through the larvae the outlines are floor and six remain. The run
    # itself stays one body (and stops: the outlines fill the frame); the warning names the options
    with pytest.raises(InputError, match="fills the first frame"):
        skeletonize_video(REAL / "drosophila_chambers", tmp_path, SkeletonParams(), progress=False, preview=False)
    assert "give --animals 6 --background temporal for several" in caplog.text
