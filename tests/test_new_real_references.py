"""The shared recordings added for issue 27 (headfixed_larva, drosophila_chambers, planaria_dish) against
reference frames whose ends and lengths were read off zoomed images by eye
(tests/data/new_real_references.csv, how: tests/data/real_references.md, last section), never from sss's
output.

As tests/test_real_references.py: each reference frame is skeletonized with the DEFAULTS (no options at
all, so several animals must be found by the defaults themselves) on a short excerpt of the recording that
ends with it, and must be either flagged or right: both ends within END_TOLERANCE x its reading
uncertainty of the reference ends (either order: only the head-fixed larva's head is told apart), and the
length within 10 %. No reference frame reported ok may have its tail cut off (a curve shorter than 85 % of
the reference), and enough reference frames must be ok that the test cannot pass by flagging everything.
A run that stops with an error reports nothing ok.

Several animals: a reference animal (``drosophila_chambers/larva3``: the larva of the third chamber from
the left; ``planaria_dish/worm2``) is matched to the run's animal whose curve lies nearest its midline (the
mean distance of the midline's points to the curve, at most half the reference length; none nearer: the
animal was not found, which counts as flagged). Animals without a reference are not checked.

planaria_dish: its H.264 file seeks slowly (about 2 s a seek, and a run reads ~90 frames spread over the
recording before it starts: 3 minutes for a 9-frame excerpt), so the module decodes it once into a folder
of lossless grey TIFF frames (the same frames, converted to grey as sss does) and the runs read that
folder. Each run costs ~2 s (6 s on the planaria's 1640x1232 frames) before its first frame, so the runs
are spread over two processes.
"""
from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from sss.errors import InputError
from sss.io.skeleton_file import load_animals
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from test_real_references import CUT_TAIL, REAL, assert_right, curve_length, reference_cases

REFERENCES = pd.read_csv(Path(__file__).parent / "data" / "new_real_references.csv")
#: the reference recording names (``folder/animalK`` for one animal of several) by the shared recording
RECORDINGS = sorted({name.split("/")[0] for name in REFERENCES.recording})
#: frames tracked before each reference frame (planaria: the slowest frames, 1640x1232; the chambers are
#: a time-lapse of 1 frame/s, whose larvae move more between frames than the others in 8)
LEAD = {"headfixed_larva": 8, "drosophila_chambers": 4, "planaria_dish": 2}
#: recordings of one animal: its curve is checked whatever its distance (it must be right where it is ok)
ONE_ANIMAL = {"headfixed_larva"}
#: recordings whose head is told apart by eye: the curve must start there (sss: the thicker end)
HEAD_KNOWN = {"headfixed_larva"}
#: the fraction of the reference (animal-)frames that must be reported ok
MIN_OK = {"headfixed_larva": 0.8, "drosophila_chambers": 0.6, "planaria_dish": 0.6}
PLANARIA_VIDEO = REAL / "planaria_dish" / "flatworms_example.mp4"
#: processes the excerpts run in (each run is one process; the test's time is mostly the runs')
WORKERS = max(1, min(2, len(os.sched_getaffinity(0))))

pytestmark = pytest.mark.skipif(not REAL.exists(), reason="../shared/realdata (the real recordings, "
                                "planaria_dish/ under GPL) is not beside the checkout")


def group_of(reference_name: str) -> str:
    return reference_name.split("/")[0]


def reference_rows(recording: str) -> pd.DataFrame:
    return REFERENCES[REFERENCES.recording.map(group_of) == recording]


def midline(row) -> np.ndarray:
    return np.array([[float(v) for v in p.split()] for p in row.midline.split(";")])


def decode_to_folder(video: Path, folder: Path) -> Path:
    """Every frame of ``video`` as an uncompressed grey TIFF ``folder/NNN.tif`` (frame i is file i)."""
    folder.mkdir(parents=True, exist_ok=True)
    cap = cv2.VideoCapture(str(video), cv2.CAP_FFMPEG)
    index = 0
    try:
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            cv2.imwrite(str(folder / f"{index:03d}.tif"), cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY),
                        [cv2.IMWRITE_TIFF_COMPRESSION, 1])
            index += 1
    finally:
        cap.release()
    assert index > 0, f"no frame decoded from {video}"
    return folder


def run_excerpt(source: Path, frame: int, lead: int, outdir: Path) -> dict:
    """The defaults on frames [frame - lead, frame]: {"error": message} when the run stops, else per
    animal of ``frame`` its ok, reasons and curve [N, 2] (frame pixels, basal end first)."""
    params = SkeletonParams(frames=(max(0, frame - lead), frame + 1))
    try:
        npz = skeletonize_video(source, outdir, params, progress=False, preview=False)
    except InputError as error:  # the run stops (a crash of the core is left to raise)
        return {"error": f"run stopped: {error}"}
    data = load_animals(npz)
    k = int(np.nonzero(data["frame"] == frame)[0][0])
    table = pd.read_csv(outdir / "frames.csv", keep_default_na=False)
    table = table[table.frame == frame]
    animals = data["ok"].shape[1]
    reasons = [str(table[table.animal == a + 1].reason.iloc[0]) if "animal" in table else str(table.reason.iloc[0])
               for a in range(animals)]
    return {"ok": [bool(data["ok"][k, a, 0]) for a in range(animals)], "reasons": reasons,
            "curves": [data["points"][k, a, 0].astype(float) for a in range(animals)]}


def _recording_runs(recording: str, base: Path) -> dict:
    """{frame: run_excerpt(...)} of one recording's reference frames (in one worker process)."""
    source = decode_to_folder(PLANARIA_VIDEO, base / "frames") if recording == "planaria_dish" else REAL / recording
    frames = sorted({int(f) for f in reference_rows(recording).frame})
    return {f: run_excerpt(source, f, LEAD[recording], base / str(f)) for f in frames}


def _frame_run(recording: str, frame: int, base: Path) -> dict:
    return run_excerpt(REAL / recording, frame, LEAD[recording], base / str(frame))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """recording -> {frame: run_excerpt(...)}, computed once for the module, in WORKERS processes: the
    planaria (decoding, then its runs) in one, the other recordings' excerpts frame by frame beside it."""
    bases = {recording: tmp_path_factory.mktemp(recording) for recording in RECORDINGS}
    with ProcessPoolExecutor(WORKERS, mp_context=multiprocessing.get_context("spawn")) as pool:
        whole = {r: pool.submit(_recording_runs, r, bases[r]) for r in RECORDINGS if r == "planaria_dish"}
        single = {(r, f): pool.submit(_frame_run, r, f, bases[r]) for r in RECORDINGS if r not in whole
                  for f in sorted({int(f) for f in reference_rows(r).frame})}
        out = {r: future.result() for r, future in whole.items()}
        for (r, f), future in single.items():
            out.setdefault(r, {})[f] = future.result()
    return out.__getitem__


def distance_to_curve(points: np.ndarray, curve: np.ndarray) -> float:
    """Mean distance of ``points`` to the polyline ``curve`` (inf for a curve with no finite point)."""
    curve = curve[np.isfinite(curve).all(axis=1)]
    if len(curve) < 2:
        return float("inf")
    a, b = curve[:-1], curve[1:]
    ab = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None] - a, ab) / np.maximum((ab ** 2).sum(1), 1e-12), 0, 1)
    nearest = a + t[..., None] * ab
    return float(np.hypot(*(points[:, None] - nearest).transpose(2, 0, 1)).min(axis=1).mean())


def matched(recording: str, row, run: dict):
    """(ok, reasons, curve or None) of the run's animal that is this reference animal."""
    if "error" in run:
        return False, run["error"], None
    if recording in ONE_ANIMAL:
        return run["ok"][0], run["reasons"][0], run["curves"][0]
    reference = midline(row)
    distances = [distance_to_curve(reference, curve) for curve in run["curves"]]
    best = int(np.argmin(distances))
    if not np.isfinite(distances[best]):
        return False, f"no curve ({'; '.join(sorted(set(run['reasons'])))})", None
    if distances[best] > row.length_px / 2:
        return False, f"not found (the nearest run animal's curve {distances[best]:.0f} px off)", None
    return run["ok"][best], run["reasons"][best], run["curves"][best]


#: (reference recording, frame) -> what sss does wrong there although the frame is reported ok (measured;
#: the head-fixed larva's excerpts that started on the dark line at head level were mended in the eleventh
#: session: the search everywhere takes the largest body that stands out and lies wholly in the frame)
FINDINGS: dict[tuple[str, int], str] = {}


@pytest.mark.parametrize("name, frame", list(reference_cases(REFERENCES, FINDINGS, name=str)))
def test_reference_frame_is_flagged_or_right(runs, name, frame):
    recording = group_of(name)
    row = next(r for r in REFERENCES.itertuples() if r.recording == name and r.frame == frame)
    ok, reasons, curve = matched(recording, row, runs(recording)[frame])
    if not ok:
        return  # flagged (or not found, or the run stopped): sss says it does not know, which is allowed
    assert_right(curve, row, recording in HEAD_KNOWN)


#: recordings with an ok reference frame whose tail is cut off (measured)
CUT_FINDINGS: dict[str, str] = {}
#: recordings with too few ok reference frames (measured)
OK_FINDINGS: dict[str, str] = {
    "drosophila_chambers": "issue 27/28: every excerpt stops: 'the body fills the first frame from edge to edge' (the "
                           "defaults find no larva, one body or six)",
    "planaria_dish": "issue 27/28: 0 of 13 ok: one animal tracked, empty_mask on every frame (no worm in the mask)",
}


def _marked(recording, findings):
    return pytest.param(recording, marks=[pytest.mark.xfail(strict=True, reason=findings[recording])]
                        if recording in findings else [])


@pytest.mark.parametrize("recording", [_marked(r, CUT_FINDINGS) for r in RECORDINGS])
def test_no_ok_reference_frame_has_its_tail_cut_off(runs, recording):
    short = {}
    for row in reference_rows(recording).itertuples():
        ok, _, curve = matched(recording, row, runs(recording)[int(row.frame)])
        if ok and curve_length(curve) < CUT_TAIL * row.length_px:
            short[f"{row.recording} {row.frame}"] = round(curve_length(curve) / row.length_px, 3)
    assert not short, f"ok frames shorter than {CUT_TAIL:.0%} of the reference (frame: length ratio): {short}"


@pytest.mark.parametrize("recording", [_marked(r, OK_FINDINGS) for r in RECORDINGS])
def test_enough_reference_frames_are_ok(runs, recording):
    results = {f"{row.recording} {row.frame}": matched(recording, row, runs(recording)[int(row.frame)])
               for row in reference_rows(recording).itertuples()}
    ok = [v[0] for v in results.values()]
    assert np.mean(ok) >= MIN_OK[recording], \
        f"{sum(ok)} of {len(ok)} reference (animal-)frames ok; flags: {[v[1] for v in results.values() if not v[0]]}"


def test_references_are_self_consistent():
    """The table itself: the midline runs from head to tail, its length is the one written, the animals of a
    recording are far enough apart to be matched by distance."""
    for row in REFERENCES.itertuples():
        points = midline(row)
        assert np.allclose(points[0], [row.head_x, row.head_y]) and np.allclose(points[-1], [row.tail_x, row.tail_y])
        assert abs(curve_length(points) - row.length_px) < 0.1
        assert 6 <= len(points) <= 16 and row.uncertainty_px > 0
        assert group_of(row.recording) in LEAD
    for (recording, frame), rows in REFERENCES.groupby([REFERENCES.recording.map(group_of), "frame"]):
        lines = [midline(r) for r in rows.itertuples()]
        for i in range(len(lines)):
            for j in range(i + 1, len(lines)):
                gap = np.hypot(*(lines[i][:, None] - lines[j][None]).transpose(2, 0, 1)).min()
                assert gap > 20, f"{recording} {frame}: two reference animals {gap:.0f} px apart"
