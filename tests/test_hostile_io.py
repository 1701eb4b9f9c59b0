"""Hostile input and output (issue 10, items 3, 4, 9, 10, 18): damaged and cut videos, frame ranges on
streams that cannot seek, unusable output directories, bad synth arguments, frames that change size.

Every video here shows a tapered tube that moves 2 px to the right per frame, so the body's position
says which source frame a row really holds: its silhouette spans x = 24 + 2 frame to 131.5 + 2 frame
(the centreline runs from 30 to 130, with round caps of radius 6 and 2), centre 77.75 + 2 frame.
"""
import contextlib
import io
import json
import os
import subprocess

import cv2
import numpy as np
import pytest

from sss.cli import main
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import shapes

SIZE = (160, 240)  # (H, W)
N_FRAMES = 40
FAST = dict(n_points=50)
CENTRE = 77.75  # x of the middle of frame 0's silhouette


def tube(frame: int):
    """The tube of ``frame``: centreline [M, 2] from x = 30 + 2 frame to 130 + 2 frame, half-width [M]."""
    s = np.linspace(0, 1, 200)
    return [(np.column_stack([30 + 2 * frame + 100 * s, np.full_like(s, 80.0)]), 6 - 4 * s)]


def frames(n=N_FRAMES):
    rng = np.random.default_rng(3)
    return [shapes.render(tube(k), rng, shape=SIZE) for k in range(n)]


def write_mjpeg_avi(path, images):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, SIZE[::-1], isColor=False)
    for image in images:
        writer.write(image)
    writer.release()
    return path


def frame_chunks(data: bytes):
    """[(start, end)) byte span of each frame chunk of an intact AVI, walking the movi list by size."""
    offset, spans = data.index(b"movi") + 4, []
    while data[offset:offset + 2] == b"00":
        size = int.from_bytes(data[offset + 4:offset + 8], "little")
        spans.append((offset, offset + 8 + size))
        offset += 8 + size + (size & 1)
    return spans


def run_cli(*args):
    """``sss ARGS`` in this process (fast; an unexpected exception fails the test): (returncode, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse: --help, a usage error
            code = exc.code
    return subprocess.CompletedProcess(args, code, out.getvalue(), err.getvalue())


def assert_one_line_error(proc, *words):
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("sss: error:"), proc.stderr
    for word in words:
        assert word in lines[0], lines[0]


def load(outdir):
    with np.load(outdir / "skeleton.npz") as data:
        return {k: data[k] for k in ("frame", "ok", "points")}, json.loads(str(data["params"]))


def assert_rows_hold_their_frames(result, min_ok):
    """Every ok row's curve sits where its frame number says the body is (a shift of one frame is 2 px)."""
    ok = result["ok"][:, 0]
    assert ok.sum() >= min_ok
    centre = result["points"][ok, 0, :, 0].mean(axis=1)
    np.testing.assert_allclose(centre, CENTRE + 2 * result["frame"][ok], atol=0.6)


# -- item 3: damaged middle frames keep the numbering; a cut file is not complete ---------------------

def test_damaged_middle_of_an_avi_keeps_true_frame_numbers(tmp_path):
    path = write_mjpeg_avi(tmp_path / "v.avi", frames())
    data = bytearray(path.read_bytes())
    spans = frame_chunks(bytes(data))
    assert len(spans) == N_FRAMES
    a, b = len(data) // 3, 2 * len(data) // 3
    data[a:b] = np.random.default_rng(0).integers(0, 256, b - a, dtype=np.uint8).tobytes()
    path.write_bytes(data)
    damaged = [k for k, (s, e) in enumerate(spans) if s < b and e > a]
    intact = [k for k in range(N_FRAMES) if k not in damaged]
    assert len(damaged) >= 10 and intact[-1] == N_FRAMES - 1

    skeletonize_video(path, tmp_path / "o", SkeletonParams(**FAST), progress=False)
    result, params = load(tmp_path / "o")
    assert list(result["frame"]) == list(range(N_FRAMES))
    table = np.genfromtxt(tmp_path / "o" / "frames.csv", delimiter=",", names=True, dtype=None, encoding=None)
    assert set(table["frame"][table["reason"] == "decode_failed"]) == set(damaged)
    assert_rows_hold_their_frames(result, min_ok=len(intact) - 6)
    assert result["ok"][[k for k in intact if k > damaged[-1]], 0].sum() >= 5  # tracked on after the gap
    assert params["frames_reported"] == N_FRAMES and params["frames_damaged"] == len(damaged)
    assert params["frames_decoded"] == len(intact) and params["complete"] is True


def test_avi_cut_in_half_is_reported_incomplete(tmp_path):
    path = write_mjpeg_avi(tmp_path / "v.avi", frames())
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])
    whole = sum(e <= len(data) // 2 for _, e in frame_chunks(data))  # frames wholly before the cut

    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--n-points", 50, "--workers", 1, "--no-progress")
    assert proc.returncode == 0, proc.stderr
    result, params = load(tmp_path / "o")
    assert params["complete"] is False
    assert params["frames_reported"] == N_FRAMES and params["frames_decoded"] in (whole, whole + 1)
    assert f"container reports {N_FRAMES} frames" in proc.stdout
    assert_rows_hold_their_frames(result, min_ok=whole - 4)


def test_avi_cut_in_half_runs_with_a_median_background(tmp_path):
    """The median samples frames the container announces; it must take them from the frames the cut
    file holds, not stop on one it announces and does not hold."""
    path = write_mjpeg_avi(tmp_path / "v.avi", frames())
    data = path.read_bytes()
    path.write_bytes(data[:len(data) // 2])
    whole = sum(e <= len(data) // 2 for _, e in frame_chunks(data))

    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--n-points", 50, "--workers", 1, "--no-progress",
                   "--background", "median")
    assert proc.returncode == 0, proc.stderr
    result, params = load(tmp_path / "o")
    assert params["complete"] is False and params["frames_decoded"] in (whole, whole + 1)
    assert list(result["frame"][:whole]) == list(range(whole))  # a row for every frame the file holds


def test_damaged_stretch_that_ffmpeg_skips_silently_is_reported(tmp_path):
    # FFmpeg reads this damaged mkv without a failed read, one concealed frame and then a jump of
    # 15 frames, so the frames after are numbered too low: the run must not call itself complete
    path = tmp_path / "v.mkv"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, SIZE[::-1], isColor=False)
    for image in frames():
        writer.write(image)
    writer.release()
    data = bytearray(path.read_bytes())
    a, b = len(data) // 3, 2 * len(data) // 3
    data[a:b] = np.random.default_rng(0).integers(0, 256, b - a, dtype=np.uint8).tobytes()
    path.write_bytes(data)

    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--n-points", 50, "--workers", 1, "--no-progress")
    assert proc.returncode == 0, proc.stderr
    result, params = load(tmp_path / "o")
    assert params["complete"] is False and params["frames_decoded"] < params["frames_reported"] == N_FRAMES
    assert "WARNING" in proc.stdout and f"container reports {N_FRAMES} frames" in proc.stdout


# -- item 4: a frame range on a raw MJPEG stream (no frame count, no seeking) ----------------------

def write_raw_mjpeg(path, images):
    path.write_bytes(b"".join(cv2.imencode(".jpg", image)[1].tobytes() for image in images))
    return path


def test_frame_range_on_a_raw_mjpeg_stream_is_labelled_truly(tmp_path):
    path = write_raw_mjpeg(tmp_path / "v.mjpeg", frames(30))
    skeletonize_video(path, tmp_path / "o", SkeletonParams(frames=(10, 20), **FAST), progress=False)
    result, params = load(tmp_path / "o")
    assert list(result["frame"]) == list(range(10, 20))
    assert_rows_hold_their_frames(result, min_ok=8)
    assert params["frames_reported"] is None and params["complete"] is True


def test_frame_range_beyond_a_raw_stream_is_a_clear_error(tmp_path):
    path = write_raw_mjpeg(tmp_path / "v.mjpeg", frames(12))
    proc = run_cli("skeletonize", path, "-o", tmp_path / "o", "--frames", "100:200")
    assert_one_line_error(proc, "v.mjpeg", "100")
    assert not (tmp_path / "o" / "skeleton.npz").exists()


# -- item 9: an unusable output directory ------------------------------------------------------------

def read_only_dir(tmp_path):
    """A directory this process cannot write in (root writes through file modes: use /sys)."""
    if os.geteuid() == 0:
        return "/sys/sss-test-out"
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o555)
    return folder / "out"


@pytest.mark.parametrize("case", ["a file", "under a file", "read-only", "name too long", "disk full"])
def test_unusable_output_directory_is_one_line_error(tmp_path, case):
    video = write_mjpeg_avi(tmp_path / "v.avi", frames(3))
    (tmp_path / "file").write_text("not a directory")
    if case == "disk full":  # every write to /dev/full fails with ENOSPC, like a full disk
        (tmp_path / "full").mkdir()
        (tmp_path / "full" / "frames.csv").symlink_to("/dev/full")
    outdir = {"a file": tmp_path / "file", "under a file": tmp_path / "file" / "out",
              "read-only": read_only_dir(tmp_path), "name too long": tmp_path / ("x" * 300),
              "disk full": tmp_path / "full"}[case]
    proc = run_cli("skeletonize", video, "-o", outdir, "--n-points", 50, "--workers", 1, "--no-progress")
    assert_one_line_error(proc)
    words = {"a file": "is a file", "under a file": "is a file", "read-only": "ermi",
             "name too long": "255", "disk full": "No space left"}[case]
    assert words in proc.stderr


# -- item 10 (parts): synth arguments, frames that change size ----------------------------------------

@pytest.mark.parametrize("args, words", [(["goldfish"], ["goldfish", "dead_trout"]),
                                         (["hydra", "--frames=-5"], ["frames", "-5"]),
                                         (["hydra", "--seed", "-1"], ["seed", "-1"])])
def test_bad_synth_arguments_are_one_line_errors(tmp_path, args, words):
    assert_one_line_error(run_cli("synth", *args, "-o", tmp_path / "o", "--quick"), *words)
    assert not (tmp_path / "o").exists()


def test_image_folder_whose_frames_change_size_names_the_file(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, image in enumerate(frames(6)):
        cv2.imwrite(str(folder / f"f{k:02d}.png"), image if k != 4 else cv2.resize(image, (120, 80)))
    proc = run_cli("skeletonize", folder, "-o", tmp_path / "o", "--background", "median")
    assert_one_line_error(proc, "f04.png", "120x80", "240x160")


# -- item 18 (parts): workers, output into the input folder, ROI coordinates --------------------------

@pytest.mark.parametrize("workers", ["0", "-3"])
def test_workers_below_one_are_rejected(tmp_path, workers):
    video = write_mjpeg_avi(tmp_path / "v.avi", frames(3))
    assert_one_line_error(run_cli("skeletonize", video, "-o", tmp_path / "o", "--workers", workers),
                          "--workers", workers)


def test_output_into_the_input_image_folder_is_refused(tmp_path):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, image in enumerate(frames(3)):
        cv2.imwrite(str(folder / f"f{k:02d}.png"), image)
    assert_one_line_error(run_cli("skeletonize", folder, "-o", folder), "input image folder", "preview.png")
    assert sorted(p.name for p in folder.iterdir()) == ["f00.png", "f01.png", "f02.png"]
    proc = run_cli("skeletonize", folder, "-o", folder / "out", "--n-points", 50, "--no-progress")
    assert proc.returncode == 0, proc.stderr  # a subfolder is fine: only the folder's own files are frames


def test_roi_coordinates_are_relative_to_the_roi_and_documented(tmp_path):
    x0, y0 = 20, 40
    video = write_mjpeg_avi(tmp_path / "v.avi", frames(4))
    params = SkeletonParams(roi=(x0, y0, 200, 90), basal=(30 - x0, 80 - y0), tips=[(130 - x0, 80 - y0)],
                            basal_mode="max-distance", epsilon=8, **FAST)
    skeletonize_video(video, tmp_path / "o", params, progress=False)
    result, _ = load(tmp_path / "o")
    assert result["ok"].all()
    np.testing.assert_allclose(result["points"][:, 0, -1, 0], 131.5 + 2 * np.arange(4) - x0, atol=1.0)  # tips
    np.testing.assert_allclose(result["points"][:, 0, :, 1], 80 - y0, atol=0.6)
    helptext = " ".join(run_cli("skeletonize", "--help").stdout.split()).replace("- ", "-")  # unwrap hyphens
    assert "relative to its top-left corner" in helptext
    docs = open(os.path.join(os.path.dirname(__file__), "..", "docs", "formats.md")).read()
    assert "--roi X Y W H" in docs and "relative to the region's top-left" in " ".join(docs.split())
