"""The arena a run keeps its bodies inside: the regions of a found arena as include regions, and
the arena that one body is kept inside by default (a dish, tank or wells with a dark outside)."""
from __future__ import annotations

from dataclasses import replace

from ..segment.arena import find_arena_in

#: one body's arena covers at least this share of the frame (the floor it moves over, not a body)
ONE_BODY_FLOOR = 0.1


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
    dark floor, which a bright-field arena's floor would be)."""
    if params.arena != "auto" or params.include or not sample:
        return params, {}
    arena = find_arena_in([frame for _, frame in sample])
    H, W = arena.shape
    if arena.kind == "frame" or sum(r.area for r in arena.regions) < ONE_BODY_FLOOR * H * W:
        return params, {}
    return within_arena(params, arena), {"arena": arena_summary(arena)}


def arena_summary(arena) -> dict:
    """What ``params`` records of the arena: its kind, grid and each region's box (and circle)."""
    return {"kind": arena.kind, "grid": list(arena.grid) if arena.grid else None,
            "regions": [{"bbox": [int(v) for v in r.bbox],
                         "circle": None if r.circle is None else [round(float(v), 1) for v in r.circle]}
                        for r in arena.regions]}
