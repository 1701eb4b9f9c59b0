"""What ``sss skeletonize`` prints when no frame is ok (sss.summary): the line says what the run found,
on generated recordings whose animals are drawn at the floor's own grey level (nothing to find)."""
import contextlib
import io
from dataclasses import replace

import cv2

from sss.cli import main
from sss.synth.several import STYLE, scene


def summary_of(arena: str, tmp_path) -> str:
    """The lines the command prints on 12 frames of ``arena`` whose three larvae are invisible."""
    images, _ = scene(arena, 3, 40.0, frames=12, style=replace(STYLE, body=STYLE.background))
    (tmp_path / "clip").mkdir()
    for k, image in enumerate(images):
        cv2.imwrite(str(tmp_path / "clip" / f"{k:03d}.png"), image)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["skeletonize", str(tmp_path / "clip"), "-o", str(tmp_path / "run"), "--no-progress"]) == 0
    return out.getvalue()


def test_a_dish_whose_animals_do_not_stand_out_says_the_dish_was_found_and_what_is_left(tmp_path):
    said = summary_of("dish", tmp_path)
    assert "0.0% ok" in said
    assert "the dish was found, but no body stands out of its floor on any of the 12 frames" in said
    assert "--masks PATH" in said and "--animals N (or auto) finds the arena" not in said


def test_a_floor_without_an_arena_points_to_the_arena_and_the_include_region(tmp_path):
    said = summary_of("open", tmp_path)
    assert "0.0% ok" in said and "--include X Y W H keeps one" in said and "was found" not in said
