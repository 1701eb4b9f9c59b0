"""A run stopped part-way (Ctrl-C, SIGTERM, SIGKILL) keeps every frame computed, leaves no process
and no chunk folder behind (docs/formats.md, "When a run stops part-way")."""
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import write_video

from sss.run.parallel import OVERLAP, UNMATCHED
from sss.synth import shapes

# long enough that a signal sent after the first rows always arrives while the chunks still run
FRAMES = 600
CHUNK = 300  # MIN_CHUNK in the child: two chunks of 300 frames
#: ``sss skeletonize VIDEO -o OUT --workers W`` in a child process, with short chunks
RUN = f"""
import signal
import sys
# as in a terminal: a test runner started in the background (bash without job control) hands its
# children SIGINT ignored, and Python then installs no KeyboardInterrupt handler
signal.signal(signal.SIGINT, signal.default_int_handler)
import sss.run.parallel
sss.run.parallel.MIN_CHUNK = {CHUNK // 2}
from sss.cli import main
sys.exit(main(["skeletonize", sys.argv[1], "-o", sys.argv[2], "--workers", sys.argv[3], "--no-progress",
               "--n-points", "50"]))
"""


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """A 600-frame video of the moving S-shaped tube on a 320x240 frame."""
    rng = np.random.default_rng(2)
    frames = []
    for i in range(FRAMES):
        arms = [(xy / 2, np.maximum(r / 2, 1.5)) for xy, r in shapes.s_shape(2 * np.pi * i / 120)]
        frames.append(shapes.render(arms, rng, shape=(240, 320)))
    return write_video(tmp_path_factory.mktemp("video") / "s.mp4", frames)


@pytest.fixture
def start():
    """start(video, out, workers): the run in a child process, in a session of its own (so that a
    signal to its process group is what Ctrl-C in a terminal sends); whatever is left of it is
    killed at the end of the test."""
    groups = []

    def run(video, out, workers):
        proc = subprocess.Popen([sys.executable, "-c", RUN, str(video), str(out), str(workers)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
        groups.append(proc.pid)
        return proc

    yield run
    for group in groups:
        try:
            os.killpg(group, signal.SIGKILL)
        except ProcessLookupError:
            pass


def csv_frames(path) -> list[int]:
    """Frame numbers in a frames.csv, once each, in order (a file being written may end mid-row)."""
    if not path.exists():
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return list(dict.fromkeys(int(r["frame"]) for r in rows if r.get("ms")))


def wait_for_rows(csv_paths, rows: int, proc, timeout=120.0):
    """Wait until each of the frames.csv files returned by ``csv_paths()`` has ``rows`` frames."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        paths = csv_paths()
        if paths and all(len(csv_frames(p)) >= rows for p in paths):
            return sorted({f for p in paths for f in csv_frames(p)})
        time.sleep(0.05)
    raise AssertionError("the run made no progress")


def chunk_csvs(out):
    paths = sorted(out.glob("chunks-*/chunk*/frames.csv"))
    return paths if len(paths) == 2 else []


def children(pid: int) -> list[int]:
    """Pids of the live child processes of ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            state, ppid = stat.rsplit(")", 1)[1].split()[:2]
            if int(ppid) == pid and state not in "ZX":
                found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in "ZX"  # a zombie has ended; only its parent has not collected it


def assert_written_part_way(out, done_before):
    """skeleton.npz loads, says complete false, holds exactly the frames of frames.csv: all those
    computed before the signal, and fewer than the whole video; no temporary file is left."""
    data = np.load(out / "skeleton.npz")
    assert json.loads(str(data["params"]))["complete"] is False
    frames = list(data["frame"])
    assert frames == csv_frames(out / "frames.csv")
    assert set(done_before) <= set(frames) and len(frames) < FRAMES
    assert data["points"].shape == (len(frames), 1, 50, 2)
    assert not list(out.glob("chunks-*")) and not (out / "points.partial").exists()
    return data


@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_a_parallel_run_stopped_part_way_writes_every_frame_computed(video, tmp_path, start, how):
    out = tmp_path / "out"
    proc = start(video, out, 2)
    done = wait_for_rows(lambda: chunk_csvs(out), 10, proc)
    workers = children(proc.pid)
    if how == "ctrl-c":
        os.killpg(proc.pid, signal.SIGINT)  # the whole foreground group, as a terminal does
    else:
        os.kill(proc.pid, signal.SIGTERM)  # the main process only, as `kill PID` does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    data = assert_written_part_way(out, done)
    first = data["frame"] < CHUNK - OVERLAP  # the second chunk starts at CHUNK - OVERLAP
    assert first.sum() >= 10 and (~first).sum() >= 10 and data["ok"][first].all()
    if data["frame"][first].max() < CHUNK - OVERLAP - 1:
        # the first chunk stopped before the frames it shares with the second: the second's arms
        # cannot be matched, so its frames are kept but flagged
        assert not data["ok"][~first].any()
        with open(out / "frames.csv", newline="") as f:
            assert all(r["reason"].endswith(UNMATCHED) for r in csv.DictReader(f)
                       if int(r["frame"]) >= CHUNK - OVERLAP)
    assert not [pid for pid in workers if alive(pid)]


def test_sigterm_on_a_sequential_run_writes_the_frames_computed(video, tmp_path, start):
    out = tmp_path / "out"
    proc = start(video, out, 1)
    done = wait_for_rows(lambda: [out / "frames.csv"], 10, proc)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert assert_written_part_way(out, done)["ok"].all()


def test_workers_die_with_their_killed_parent_and_a_rerun_cleans_up(video, tmp_path, start):
    out = tmp_path / "out"
    proc = start(video, out, 2)
    wait_for_rows(lambda: chunk_csvs(out), 5, proc)
    workers = children(proc.pid)
    assert len(workers) == 2
    proc.kill()
    proc.communicate(timeout=10)
    deadline = time.monotonic() + 5.0
    while any(alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [pid for pid in workers if alive(pid)]
    assert list(out.glob("chunks-*"))  # nothing could remove it: the next run does
    rerun = subprocess.run([sys.executable, "-m", "sss.cli", "skeletonize", str(video), "-o", str(out),
                            "--frames", "0:3", "--workers", "1", "--no-progress"], capture_output=True, text=True)
    assert rerun.returncode == 0, rerun.stderr
    assert not list(out.glob("chunks-*"))
    assert list(np.load(out / "skeleton.npz")["frame"]) == [0, 1, 2]


def test_an_interrupt_that_lands_inside_compiled_code_still_exits_as_interrupted(tmp_path, monkeypatch, capsys):
    """A SIGTERM raised while numba runs comes out as a SystemError caused by the KeyboardInterrupt
    (seen once in CI): sss still exits 130 with its one line, not a traceback."""
    from sss import cli

    def stopped_inside_numba(args):
        try:
            raise KeyboardInterrupt("SIGTERM")
        except KeyboardInterrupt as interrupt:
            raise SystemError("CPUDispatcher(<function _march>) returned a result with an exception set") \
                from interrupt

    monkeypatch.setattr(cli, "_skeletonize", stopped_inside_numba)
    assert cli.main(["skeletonize", str(tmp_path / "in.mp4"), "-o", str(tmp_path / "out")]) == 130
    assert "sss: interrupted" in capsys.readouterr().err
    monkeypatch.setattr(cli, "_skeletonize", lambda args: (_ for _ in ()).throw(SystemError("a real bug")))
    with pytest.raises(SystemError):
        cli.main(["skeletonize", str(tmp_path / "in.mp4"), "-o", str(tmp_path / "out")])


class RawFile:
    """A writer's raw curves file whose flush does ``on_flush`` after flushing (a signal, a full disk)."""

    def __init__(self, raw, on_flush):
        self.raw, self.on_flush = raw, on_flush

    def write(self, data):
        return self.raw.write(data)

    def flush(self):
        self.raw.flush()
        self.on_flush()

    def close(self):
        self.raw.close()


def writer_of_one_frame(tmp_path, on_flush):
    """(a SkeletonWriter with frame 0 written, whose raw file then does ``on_flush``, a result)."""
    from sss.io.output import SkeletonWriter
    from sss.track.result import flagged_result

    writer = SkeletonWriter(tmp_path, 1, 5)
    result = flagged_result(1, 5, ["empty_mask"])
    result.ms = 0.0
    writer.add(0, result)
    writer.raw = RawFile(writer.raw, on_flush)
    return writer, result


@pytest.fixture
def python_sigint():
    """SIGINT with Python's own handler (a KeyboardInterrupt) while the test runs: a test runner
    started in the background hands its processes SIGINT ignored (see RUN)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_signal_while_a_frame_is_written_is_handled_once_it_is_written(tmp_path, python_sigint):
    # Ctrl-C (SIGINT) while a frame's curves are flushed to disk: the frame is written whole (its
    # rows in frames.csv and its curves), then the KeyboardInterrupt comes, and skeleton.npz holds
    # exactly the frames of frames.csv, the interrupted one too
    writer, result = writer_of_one_frame(tmp_path, lambda: os.kill(os.getpid(), signal.SIGINT))  # (delivered at once)
    with pytest.raises(KeyboardInterrupt):
        writer.add(1, result)
    data = np.load(writer.close(10.0, {}))
    assert list(data["frame"]) == [0, 1] == csv_frames(tmp_path / "frames.csv")


def test_a_write_that_fails_part_way_leaves_the_frames_before_it_whole(tmp_path):
    # a full disk while a frame's curves are flushed: that frame is cut, the writer says it is broken
    # (the driver then adds nothing more: the frames it still held are not written after it), and
    # skeleton.npz holds exactly the frames of frames.csv before it
    def full_disk():
        raise OSError(28, "No space left on device")

    writer, result = writer_of_one_frame(tmp_path, full_disk)
    assert not writer.broken
    with pytest.raises(OSError):
        writer.add(1, result)
    assert writer.broken
    data = np.load(writer.close(10.0, {}))
    assert list(data["frame"]) == [0] == csv_frames(tmp_path / "frames.csv")
