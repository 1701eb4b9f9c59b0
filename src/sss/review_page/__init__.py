"""The review page of a run (``sss review`` writes ``review/index.html`` beside the sheets): one HTML
file, opened from disk (file://, no server, no network), that shows a timeline of the run (ok, flagged
or dropped per frame and arm; the stretches of :mod:`sss.review` to look at), the frames with the
curves drawn over them (scrubbed with the keyboard), and buttons that make corrections (flip, drop,
restart from points dragged onto the body); it writes them as a corrections file in the format
``--corrections`` reads (:mod:`sss.track.corrections`), the corrections already applied included.

Beside it: ``curves/cNNNNN.js`` (the curves of CHUNK frames each, loaded by the page when one of
their frames is shown) and ``frames/<frame>.jpg`` (images of a bounded set of frames: the stretches
with some context and one frame in every few; the page shows the nearest one and says so). The page
itself is ``page.html`` with ``page.css`` and ``page.js`` inlined (package data of this package).
"""
from __future__ import annotations

import json
import shutil
from importlib import resources
from pathlib import Path

import cv2
import numpy as np

from ..io.skeleton_file import open_points
from . import data

#: long side of the frame images, px (larger frames are reduced)
IMAGE_SIDE = 960
JPEG_QUALITY = 80


def write_page(reviewdir, run, stretches, source, outdir, budget: int = 1500) -> Path:
    """Write index.html, curves/ and frames/ of the review page into ``reviewdir``: ``run`` and
    ``stretches`` as :mod:`sss.review` found them, ``source`` the run's frames
    (:class:`sss.plots.review_sheet.open_source`), ``budget`` the most frame images written.
    Returns index.html's path."""
    reviewdir = Path(reviewdir)
    for sub in ("curves", "frames"):
        shutil.rmtree(reviewdir / sub, ignore_errors=True)
        (reviewdir / sub).mkdir(parents=True)
    points = open_points(Path(outdir) / "skeleton.npz")
    idx = write_curves(reviewdir / "curves", points, run)
    rows = data.image_rows(len(run.frame), stretches, budget)
    shape, images = write_images(reviewdir / "frames", source, [int(run.frame[r]) for r in rows])
    meta = page_meta(run, stretches, outdir, source, len(idx), shape, images)
    page = reviewdir / "index.html"
    page.write_text(fill_page(meta), encoding="utf-8")
    return page


def write_curves(folder: Path, points, run) -> np.ndarray:
    """curves/cNNNNN.js, one per CHUNK frames (:func:`sss.review_page.data.chunk_rows`); returns the
    indices of the curve points kept."""
    n_points = points.shape[2] if len(points.shape) == 4 else 0
    idx = data.curve_indices(n_points)
    for number, a in enumerate(range(0, len(run.frame), data.CHUNK)):
        b = min(a + data.CHUNK, len(run.frame))
        rows = data.chunk_rows(points[a:b] if n_points else np.zeros((b - a, run.tips.shape[1], 0, 2)),
                               run.basal[a:b], run.tips[a:b], idx)
        (folder / f"c{number:05d}.js").write_text(data.chunk_script(number, rows))
    return idx


def write_images(folder: Path, source, frames: list[int]) -> tuple[tuple | None, list[int]]:
    """frames/<frame>.jpg of each of ``frames`` the source can read (reduced to IMAGE_SIDE);
    returns the shape of the frames as read (None: none could be read) and the frames written."""
    shape, written = None, []
    for k, gray in source.stream(frames):
        written.append(int(k))
        shape = gray.shape
        (folder / f"{k}.jpg").write_bytes(jpeg(gray))
    return shape, written


def jpeg(gray: np.ndarray) -> bytes:
    """A frame as the page's JPEG: reduced to IMAGE_SIDE on its long side when larger."""
    f = min(1.0, IMAGE_SIDE / max(gray.shape[:2]))
    if f < 1:
        gray = cv2.resize(gray, (round(gray.shape[1] * f), round(gray.shape[0] * f)), interpolation=cv2.INTER_AREA)
    return cv2.imencode(".jpg", gray, [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])[1].tobytes()


def page_meta(run, stretches, outdir, source, curve_points: int, shape, images: list[int]) -> dict:
    """Everything the page needs besides the curves and images (embedded in index.html)."""
    arms = int(run.ok.shape[1])
    names, index = data.reason_table(run.reasons, arms)
    width, height = data.frame_size(run.basal, run.tips, shape)
    return {
        "outdir": str(outdir), "video": str(source.path) if source.path else None, "n": len(run.frame),
        "frames": data.frame_numbers(run.frame), "arms": arms, "animal": run.params.get("animal"),
        "animals_in_video": run.params.get("animals_in_video"), "width": width, "height": height,
        "chunk": data.CHUNK, "curve_points": curve_points, "quarter": data.QUARTER, "missing": data.MISSING,
        "status": data.b64(data.status_codes(run.ok, run.reasons), np.uint8),
        "reasons": names, "reason_index": data.b64(index, np.uint16), "images": images,
        "stretches": [{"kind": s.kind, "start": s.start, "stop": s.stop, "first": s.first, "last": s.last,
                       "reasons": s.reasons, "fixes": s.fixes} for s in stretches],
        "applied": run.params.get("corrections") or [], "serve": False,
    }


def fill_page(meta: dict) -> str:
    """page.html with page.css, page.js and ``meta`` (JSON) filled in."""
    here = resources.files(__package__)
    page = here.joinpath("page.html").read_text(encoding="utf-8")
    text = json.dumps(meta, separators=(",", ":")).replace("</", "<\\/")
    return (page.replace("/*PAGE_CSS*/", here.joinpath("page.css").read_text(encoding="utf-8"))
            .replace("/*PAGE_JS*/", here.joinpath("page.js").read_text(encoding="utf-8"))
            .replace("/*PAGE_META*/", text))
