"""The arena a run keeps its bodies inside: the regions of a found arena as include regions, and
the arena that one body is kept inside by default (a dish, tank or wells with a dark outside)."""
from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np

from ..errors import InputError
from ..io.video import open_frames
from ..segment.arena import arena_from_include, find_arena_in
from ..segment.arena_regions import frame_arena
from ..segment.choose import make_segmenter
from .sequential import frame_channel

#: frames (spread over the video) whose median a several-animal run's arena is found in
ARENA_FRAMES = 9
#: one body's arena covers at least this share of the frame (the floor it moves over, not a body)
ONE_BODY_FLOOR = 0.1


def find_run_arena(params, source, frames):
    """The arena of a run: the ``include`` regions when given, none for ``arena: none``, else found
    in the median of frames spread over the video."""
    shape = tuple(frames.shape[:2])
    if params.include and params.arena != "none":
        return arena_from_include(shape, params.include)
    if params.arena == "none":
        return frame_arena(shape, 0.0)
    picks = np.unique(np.linspace(frames.start, frames.start + max(len(frames), 1) - 1, ARENA_FRAMES).astype(int))
    sample = [gray for pick in picks
              for _, gray in open_frames(source, params.roi, (int(pick), int(pick) + 1), frame_channel(params))]
    if not sample:
        raise InputError(f"no frame of {source} could be read to find the arena")
    return find_arena_in(sample)


def within_arena(params, arena):
    """``params`` whose include regions are the arena's (where the bodies are: the threshold is
    chosen from them, and nothing outside is body), or ``params`` when the arena is the whole frame."""
    return replace(params, include=[r.outline.tolist() for r in arena.regions]) if arena.kind != "frame" else params


def resolve_arena(params, sample) -> tuple:
    """(``params``, a record): one body with ``arena: auto`` and no ``include`` regions is kept inside
    the arena found in the median of ``sample`` ((index, frame) spread over the recording) when that
    is a dish, a tank or wells: a dark outside, the walls, a rim or drawn chamber lines are never the
    body, and they would be the largest dark region of the frame. A frame without one is the arena, and
    so is one whose floor covers less than ONE_BODY_FLOOR of the frame (the bright body itself on a
    dark floor, which a bright-field arena's floor would be), and one whose largest body lies along its
    edge on half the sample's frames with a body or more (:func:`hugs_the_edge`: a wall's shading
    inside the floor, not an animal moving over it)."""
    if params.arena != "auto" or params.include or not sample:
        return params, {}
    arena = find_arena_in([frame for _, frame in sample])
    H, W = arena.shape
    if arena.kind == "frame" or sum(r.area for r in arena.regions) < ONE_BODY_FLOOR * H * W:
        return params, {}
    inside = within_arena(params, arena)
    if hugs_the_edge(inside, arena, sample):
        return params, {}
    return inside, {"arena_found": arena_summary(arena)}


def hugs_the_edge(params, arena, sample) -> bool:
    """The largest body that ``params`` (kept inside ``arena``) finds touches the arena's edge on half
    or more of the ``sample``'s frames with a body."""
    edge = ~cv2.erode(arena.mask().view(np.uint8), np.ones((5, 5), np.uint8)).view(bool)
    touching = []
    for _, frame in sample:
        segmenter = make_segmenter(params)
        gray, bgr = segmenter.grey(frame)
        seg = segmenter.segment(gray, bgr)
        if seg is not None and not seg.low_contrast:
            x0, y0, x1, y1 = seg.box
            touching.append(bool((seg.mask & edge[y0:y1, x0:x1]).any()))
    return bool(touching) and np.mean(touching) >= 0.5


def arena_summary(arena) -> dict:
    """What ``params`` records of the arena: its kind, grid and each region's box (and circle)."""
    return {"kind": arena.kind, "grid": list(arena.grid) if arena.grid else None,
            "regions": [{"bbox": [int(v) for v in r.bbox],
                         "circle": None if r.circle is None else [round(float(v), 1) for v in r.circle]}
                        for r in arena.regions]}
