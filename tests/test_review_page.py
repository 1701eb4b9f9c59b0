"""The review page (issue 31) in a real browser: headless Chromium (Debian's ``chromium``, driven by
Playwright with that executable) opens ``review/index.html`` of a run from disk, scrubs with the
keyboard, makes a drop, a flip and a restart (points dragged), downloads the corrections, and
``sss skeletonize --corrections`` with that file changes exactly those frames. The test also takes
the screenshot of docs/img/review_page.png."""
import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from conftest import write_video
from sss.cli import main
from sss.synth import shapes

sync_api = pytest.importorskip("playwright.sync_api", reason="the review page is tested with Playwright "
                                                              "(pip install -r environment.txt)")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on PATH to open the review page in "
                                                         "(Debian: apt-get install chromium; .ci/run installs it)")
SCREENSHOT = Path(__file__).resolve().parents[1] / "docs" / "img" / "review_page.png"
OPTIONS = ["--threshold", "otsu", "--animals", "1", "--workers", "1", "--n-points", "200", "--no-progress"]
BLANK, FLIP, RESTART = range(20, 24), (40, 45), 50


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """60 frames of the S-shaped tube, frames 20-23 blank (one flagged stretch), and its run."""
    folder = tmp_path_factory.mktemp("page")
    rng = np.random.default_rng(3)
    frames = [shapes.render(shapes.s_shape(2 * np.pi * i / 120), rng) for i in range(60)]
    for k in BLANK:
        frames[k] = np.full_like(frames[k], 200)
    video = write_video(folder / "tube.mp4", frames)
    with pytest.MonkeyPatch.context() as mp:  # relative paths: the page (its screenshot) names no temporary folder
        mp.chdir(folder)
        assert main(["skeletonize", "tube.mp4", "-o", "run", *OPTIONS]) == 0
        assert main(["review", "run"]) == 0
    return video, folder


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield chromium
        chromium.close()


def open_page(browser, path):
    page = browser.new_page(viewport={"width": 1200, "height": 800}, accept_downloads=True)
    errors = []
    page.on("pageerror", errors.append)
    page.goto(path.as_uri())
    page.wait_for_function("window.sssFirstDrawn !== undefined", timeout=10_000)
    return page, errors


def arrays(outdir) -> dict:
    with np.load(outdir / "skeleton.npz") as d:
        return {**{k: d[k] for k in ("points", "basal", "tips", "ok")}, "params": json.loads(str(d["params"]))}


def frame_shown(page) -> int:
    return int(page.inner_text("#frame-no"))


def go_to(page, frame):
    page.fill("#goto", str(frame))
    page.press("#goto", "Enter")
    page.locator("body").click(position={"x": 5, "y": 5})  # the keys go to the page again
    assert frame_shown(page) == frame


def test_the_page_makes_the_corrections_it_shows(run, browser, tmp_path):
    video, folder = run
    page, errors = open_page(browser, folder / "run" / "review" / "index.html")
    assert frame_shown(page) == BLANK[0]                     # it opens on the first stretch
    page.keyboard.press("ArrowRight")
    assert frame_shown(page) == BLANK[0] + 1
    page.keyboard.press("Shift+ArrowRight")
    assert frame_shown(page) == BLANK[0] + 11
    page.keyboard.press("ArrowLeft")
    assert frame_shown(page) == BLANK[0] + 10

    page.click("#stretches li >> nth=0")                     # the stretch selected: drop it
    assert page.input_value("#sel-start") == str(BLANK[0]) and page.input_value("#sel-stop") == str(BLANK[-1])
    page.click("#btn-drop")

    go_to(page, FLIP[0])                                     # a selection by keys: flip it
    page.keyboard.press("[")
    for _ in range(FLIP[1] - FLIP[0]):
        page.keyboard.press("ArrowRight")
    page.keyboard.press("]")
    page.keyboard.press("f")

    go_to(page, RESTART)                                     # restart points: the tracker's, one dragged
    page.click("#btn-points")
    basal = page.evaluate("sssPage.handleClient(0)")
    page.mouse.move(basal["x"], basal["y"])
    page.mouse.down()
    page.mouse.move(basal["x"] + 3, basal["y"] + 1, steps=3)
    page.mouse.up()
    page.click("#btn-restart")
    go_to(page, FLIP[0] + 2)
    page.screenshot(path=str(SCREENSHOT))

    with page.expect_download() as download:
        page.click("#btn-download")
    assert download.value.suggested_filename == "corrections.yaml"
    corrections = tmp_path / "corrections.yaml"
    download.value.save_as(corrections)
    assert errors == []
    entries = yaml.safe_load(corrections.read_text())
    assert [next(iter(e)) for e in entries] == ["flip", "restart", "drop"]
    assert entries[0] == {"flip": list(FLIP)} and entries[2] == {"drop": [BLANK[0], BLANK[-1]]}
    restart = entries[1]["restart"]
    before = arrays(folder / "run")
    assert restart["frame"] == RESTART
    np.testing.assert_allclose(restart["tips"], before["tips"][RESTART], atol=0.2)  # as tracked
    moved = np.subtract(restart["basal"], before["basal"][RESTART])
    assert 1 < moved[0] < 10 and abs(moved[1]) < 4             # dragged right, a little down

    fixed = folder / "fixed"
    assert main(["skeletonize", str(video), "-o", str(fixed), *OPTIONS, "--corrections", str(corrections)]) == 0
    after = arrays(fixed)
    with open(fixed / "frames.csv", newline="") as f:
        reasons = {int(row["frame"]): row["reason"] for row in csv.DictReader(f)}
    for k in range(60):
        assert ("dropped_by_user" in reasons[k]) == (k in BLANK)
    assert np.isnan(after["points"][list(BLANK)]).all()
    a, b = FLIP
    np.testing.assert_allclose(after["points"][a:b + 1], before["points"][a:b + 1, :, ::-1])
    np.testing.assert_allclose(after["points"][b + 1:RESTART], before["points"][b + 1:RESTART])
    assert after["ok"][RESTART:].all()
    assert {"restart": restart} in after["params"]["corrections"]


def test_the_page_reads_the_corrections_a_run_was_made_with(run, browser, tmp_path):
    """A corrected run's page starts from its corrections: the file it writes keeps them."""
    video, folder = run
    applied = tmp_path / "applied.yaml"
    applied.write_text("- drop: [5, 7]\n")
    assert main(["skeletonize", str(video), "-o", str(tmp_path / "again"), *OPTIONS, "--corrections",
                 str(applied)]) == 0
    assert main(["review", str(tmp_path / "again")]) == 0
    page, errors = open_page(browser, tmp_path / "again" / "review" / "index.html")
    assert page.inner_text("#corrections li.applied").startswith("drop: [5, 7] (applied in this run)")
    assert yaml.safe_load(page.evaluate("sssPage.yaml()")) == [{"drop": [5, 7]}] and errors == []


def planted(folder, arms=1, **params):
    """A 60-frame planted run (test_review.plant) with frames 10-13 flagged, ``params`` added, and its review."""
    from test_review import plant

    from sss.io.skeleton_file import load_skeleton, save_skeleton
    from sss.review import review

    run = plant(folder, 60, arms=arms, reasons={k: ["arms_share_tip" if arms > 1 else "empty_mask"]
                                                for k in range(10, 14)})
    d = load_skeleton(run / "skeleton.npz")
    save_skeleton(run / "skeleton.npz", d["points"], d["basal"], d["tips"], d["ok"], d["frame"], d["fps"],
                  {**d["params"], **params})
    review(run)
    return run / "review" / "index.html"


def test_several_arms_restart_with_a_tip_each_and_cannot_flip(browser, tmp_path):
    page, errors = open_page(browser, planted(tmp_path / "arms", arms=2))
    assert page.is_disabled("#btn-flip") and page.inner_text("#image-note").startswith("no frame images")
    go_to(page, 20)
    page.keyboard.press("r")
    page.keyboard.press("Enter")
    [entry] = yaml.safe_load(page.evaluate("sssPage.yaml()"))
    assert entry["restart"]["frame"] == 20 and len(entry["restart"]["tips"]) == 2 and errors == []
    assert entry["restart"]["tips"] == [[320.0, 120.0], [320.0, 180.0]]  # the tracker's points


def test_one_animal_of_several_names_it_and_cannot_restart(browser, tmp_path):
    page, errors = open_page(browser, planted(tmp_path / "animal", animal=2, animals_in_video=3))
    assert page.is_disabled("#btn-points")
    page.keyboard.press("d")                                  # the first stretch is selected on opening
    assert yaml.safe_load(page.evaluate("sssPage.yaml()")) == [{"drop": [10, 13], "animal": 2}] and errors == []


def test_served_page_shows_each_frame_and_saves_the_corrections(run, browser):
    """``sss review --serve``: the frame's own image decoded from the video; Save writes review/corrections.yaml."""
    import threading

    from sss.plots.review_sheet import open_source
    from sss.review_page.serve import make_server

    video, folder = run
    server = make_server(folder / "run" / "review", open_source(video, {}, folder))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        asked = []
        page.on("request", lambda request: asked.append(request.url.rsplit("/", 2)[-2:]))
        page.goto(f"http://127.0.0.1:{server.server_address[1]}/")
        page.wait_for_function("window.sssShown !== undefined")
        assert ["frame", f"{BLANK[0]}.jpg"] in asked            # decoded on demand, not frames/
        page.keyboard.press("d")
        page.click("#btn-save")
        page.wait_for_function("document.getElementById('message').textContent.startsWith('saved')")
        saved = folder / "run" / "review" / "corrections.yaml"
        assert yaml.safe_load(saved.read_text()) == [{"drop": [BLANK[0], BLANK[-1]]}]
    finally:
        server.shutdown()
        server.server_close()
