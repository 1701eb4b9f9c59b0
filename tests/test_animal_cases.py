"""The workflow's several-animal case study (sss.synth.several.generate, config case ``swimmers``)
against its ground truth, and one animal cut from a multi-animal run as a single body's files
(sss.io.animal_output.write_animal: what rule animal_skeleton writes for results/<case>/animal<k>/)."""
import numpy as np
import pandas as pd
import pytest
from scipy.spatial import cKDTree

from sss.io.animal_output import write_animal
from sss.io.skeleton_file import load_animals, load_skeleton, params_from_skeleton
from sss.params import SkeletonParams
from sss.run import skeletonize_video
from sss.synth import generate, shapes


@pytest.fixture(scope="module")
def swimmers(tmp_path_factory):
    work = tmp_path_factory.mktemp("swimmers")
    meta = generate("swimmers", work / "data")
    npz = skeletonize_video(work / "data" / meta["video"], work / "run", SkeletonParams(animals=3), progress=False)
    with np.load(work / "data" / "truth.npz") as truth:
        return work, meta, npz, {k: truth[k] for k in truth.files}


def edge_gaps(truth) -> np.ndarray:
    """Per frame, the least distance between the true silhouettes of animals 1 and 2 (< 0: overlap)."""
    out = []
    for centrelines, radii in zip(truth["centerlines"], truth["radius"]):
        distance, nearest = cKDTree(centrelines[0]).query(centrelines[1])
        out.append((distance - radii[0][nearest] - radii[1]).min())
    return np.array(out)


def test_generator_suggests_three_animals_and_keeps_them_apart_but_the_crossing(swimmers):
    _, meta, _, truth = swimmers
    assert meta["animals"] == meta["skeletonize"]["animals"] == 3
    assert truth["centerlines"].shape == (100, 3, 600, 2)
    apart = np.array([[cKDTree(frame[a]).query(frame[b])[0].min() for a, b in ((0, 2), (1, 2))]
                      for frame in truth["centerlines"]])
    assert 15 <= (edge_gaps(truth) < 0).sum() <= 40 and (apart > 40).all()


def test_each_animal_is_accurate_with_its_identity_and_the_crossing_right_where_ok(swimmers):
    _, _, npz, truth = swimmers
    data = load_animals(npz)
    ok = data["ok"].all(axis=2)
    overlap = edge_gaps(truth) < 0
    assert ok[:, 2].all() and ok[:, :2].mean() >= 0.6
    for animal in range(3):
        errors = []
        for k in np.flatnonzero(ok[:, animal]):
            curve, centreline, radius = data["points"][k, animal, 0], truth["centerlines"][k, animal], \
                truth["radius"][k, animal]
            assert np.hypot(*(curve[0] - centreline[0])) < np.hypot(*(curve[0] - centreline[-1]))  # head first
            error = shapes.curve_errors(curve, centreline, radius, exclude_start=radius[0] + 1)
            if overlap[k]:  # tracked through the crossing (sss.track.contact): on its own body, within 3 px
                other = truth["centerlines"][k, 1 - animal]
                assert error.max() <= 3.0 and error.mean() < cKDTree(other).query(curve)[0].mean(), (k, animal)
            else:
                errors.append(error)
        assert np.concatenate(errors).mean() <= 0.15, animal


def test_one_animal_cut_out_is_a_single_body_file(swimmers, tmp_path):
    work, _, npz, _ = swimmers
    whole, rows = load_animals(npz), pd.read_csv(work / "run" / "frames.csv", keep_default_na=False)
    for animal in (1, 3):
        path = write_animal(npz, work / "run" / "frames.csv", animal, tmp_path / f"animal{animal}")
        one = load_skeleton(path)
        assert one["points"].shape == (100, 1, 1000, 2)
        np.testing.assert_array_equal(one["points"], whole["points"][:, animal - 1])
        np.testing.assert_array_equal(one["ok"], whole["ok"][:, animal - 1])
        assert one["params"]["animal"] == animal and params_from_skeleton(path).animals == 1
        table = pd.read_csv(path.parent / "frames.csv", keep_default_na=False)
        assert "animal" not in table and len(table) == 100
        assert (table["status"] == "ok").tolist() == one["ok"][:, 0].tolist()
        assert table["reason"].tolist() == rows[rows["animal"] == animal]["reason"].tolist()
    with pytest.raises(ValueError, match="animals 1..3, not 4"):
        write_animal(npz, work / "run" / "frames.csv", 4, tmp_path / "animal4")


def test_corrections_name_their_animal_and_apply_to_it_alone(swimmers, tmp_path):
    from sss.run.corrected import write_animals_corrected
    from sss.track.corrections import DROPPED, load_corrections

    work, _, npz, _ = swimmers
    fixes = load_corrections([{"flip": [0, 99], "animal": 1}, {"drop": [10, 12], "animal": 3}], origin="fixes.yaml")
    path = write_animals_corrected(work / "run", tmp_path, fixes)
    before, after = load_animals(npz), load_animals(path)
    np.testing.assert_array_equal(after["points"][:, 0, 0], before["points"][:, 0, 0, ::-1])   # animal 1 flipped
    np.testing.assert_array_equal(after["points"][:, 1], before["points"][:, 1])               # animal 2 as it was
    assert np.isnan(after["points"][10:13, 2]).all() and not after["ok"][10:13, 2].any()
    np.testing.assert_array_equal(after["ok"][:, :2], before["ok"][:, :2])
    rows = pd.read_csv(tmp_path / "frames.csv", keep_default_na=False)
    assert (rows[(rows.animal == 3) & rows.frame.between(10, 12)]["reason"] == DROPPED).all()
    assert after["params"]["corrections"] == fixes.entries()
    one = load_skeleton(write_animal(path, tmp_path / "frames.csv", 3, tmp_path / "animal3"))
    assert one["params"]["corrections"] == [{"drop": [10, 12]}]          # this animal's, as one body's


@pytest.mark.parametrize("entries, animals, message", [
    ([{"drop": [3, 5]}], 3, "fixes.yaml: drop: [3, 5]: this run has 3 animals; say which one"),
    ([{"drop": [3, 5], "animal": 4}], 3, "fixes.yaml: animal: 4: this run has 3 animal"),
    ([{"drop": [3, 5], "animal": 2}], 1, "leave animal out for a one-body run"),
])
def test_corrections_that_do_not_fit_the_animals_are_refused(entries, animals, message):
    from sss.errors import InputError
    from sss.track.corrections import load_corrections

    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_corrections(entries, origin="fixes.yaml").check_animals(animals)


def test_a_restart_cannot_name_an_animal():
    from sss.errors import InputError
    from sss.track.corrections import load_corrections

    with pytest.raises(InputError, match="a restart cannot name an animal"):
        load_corrections([{"restart": {"frame": 3, "basal": [1, 2], "tips": [[5, 6]]}, "animal": 1}])


def test_an_animals_review_offers_fixes_that_name_it(swimmers, tmp_path):
    from sss.review import review

    work, meta, npz, _ = swimmers
    write_animal(npz, work / "run" / "frames.csv", 2, tmp_path / "animal2")
    index = review(tmp_path / "animal2", video=work / "data" / meta["video"])
    table = pd.read_csv(index.parent / "index.csv", keep_default_na=False)
    contact = table[table.kind == "contact"]
    # the stretches of the crossing that were not tracked through (sss.track.contact), each dropped for animal 2
    assert len(contact) >= 1 and all(fix.startswith("{drop: [") and fix.endswith("animal: 2}") for fix in contact.fix)
    assert "restart" not in " ".join(table.fix) + " ".join(table.alternative)


def test_a_run_whose_counted_animals_do_not_fit_the_corrections_is_kept_uncorrected(swimmers, tmp_path):
    from sss.errors import InputError
    from sss.run import skeletonize_corrected
    from sss.track.corrections import load_corrections

    work, meta, _, _ = swimmers
    fixes = load_corrections([{"drop": [3, 5], "animal": 4}], origin="fixes.yaml")
    params = SkeletonParams(animals="auto", frames=(0, 20))
    with pytest.raises(InputError, match="animal: 4: this run has 3 animal"):
        skeletonize_corrected(work / "data" / meta["video"], tmp_path, params, fixes, progress=False)
    kept = load_animals(tmp_path / "skeleton.npz")
    assert kept["points"].shape[:2] == (20, 3) and "corrections" not in kept["params"]
    assert (tmp_path / "frames.csv").exists() and not list(tmp_path.glob("animals-*"))
