"""The robustness grid: each base body's default recording, changed one factor at a time (and in a few
combinations), as named cells (:class:`Cell`)."""
from __future__ import annotations

from dataclasses import asdict, replace

from .recording import Cell, Recording

# -------------------------------------------------------------------------------------------- grid


def default_recording(base: str, frames: int = 60) -> Recording:
    """The default cell of a base body: a clean recording (noise 3, blur 0.8, 10 % gradient, a plain
    floor, PNG frames); the larva's tail fades to half the head's contrast."""
    return Recording(base=base, frames=frames, faint=0.5 if base == "larva" else 1.0)


def one_factor_cells(base: str, changes: list[tuple[str, str, dict]], frames: int) -> list[Cell]:
    """The base's default cell and one cell per (axis, value label, Recording fields to change)."""
    default = default_recording(base, frames)
    cells = [Cell(f"{base}-default", "default", "", default)]
    for axis, value, change in changes:
        cells.append(Cell(f"{base}-{axis}-{value}".replace(" ", "_"), axis, value, replace(default, **change)))
    return cells


def grid(frames: int = 60) -> list[Cell]:
    """Every cell of the robustness grid: per base body its default and one change at a time, plus a
    few combinations that real recordings bring together; ``frames`` frames with the body each."""
    larva = [("faint", f"{f:g}", {"faint": f}) for f in (1.0, 0.25, 0.1, 0.05, 0.02)] + \
        [("length", f"{v}", {"length": float(v)}) for v in (25, 50, 200, 400)] + \
        [("width", f"{w:g}", {"width": w}) for w in (0.6, 1.6)] + \
        [("noise", f"{n:g}", {"noise": float(n)}) for n in (1, 8, 15)] + \
        [("blur", f"{b:g}", {"blur": float(b)}) for b in (2, 4)] + \
        [("gradient", f"{g:g}", {"gradient": g}) for g in (0.3, 0.6)] + [("flicker", "0.15", {"flicker": 0.15})] + \
        [("jpeg", f"q{q}", {"container": "jpg", "quality": q}) for q in (90, 60, 30)] + \
        [("video", "mp4v", {"container": "mp4v"}), ("video", "mjpg q50", {"container": "mjpg", "quality": 50}),
         ("interlace", "fields", {"interlace": True}), ("dither", "16 levels", {"dither": True})] + \
        [("empty start", f"{n}", {"empty_start": n}) for n in (5, 50)] + \
        [("leave", "out and back", {"leave": True, "speed": 6.0, "frames": max(frames, 140)}),
         ("blurred opening", "10", {"blurred_opening": 10}),
         ("motion", "headfixed T8", {"motion": "headfixed", "period": 8.0}),
         ("speed", "0.3", {"speed": 0.3}), ("speed", "6", {"speed": 6.0})] + \
        [("background", b, {"background": b}) for b in ("grainy", "agar", "projected", "chambers", "walls", "rim")] + \
        [("polarity", "bright", {"polarity": "bright"})]
    worm = [("length", "50", {"length": 50.0}), ("length", "200", {"length": 200.0}),
            ("width", "0.6", {"width": 0.6}), ("width", "1.6", {"width": 1.6}),
            ("noise", "15", {"noise": 15.0}), ("blur", "3", {"blur": 3.0}),
            ("background", "agar", {"background": "agar"}), ("jpeg", "q30", {"container": "jpg", "quality": 30}),
            ("empty start", "5", {"empty_start": 5}), ("polarity", "bright", {"polarity": "bright"}),
            ("speed", "4", {"speed": 4.0})]
    eel = [("noise", "15", {"noise": 15.0}), ("blur", "3", {"blur": 3.0}), ("speed", "6", {"speed": 6.0}),
           ("video", "mp4v", {"container": "mp4v"}), ("background", "walls", {"background": "walls"}),
           ("gradient", "0.4", {"gradient": 0.4})]
    arm = [("speed", "T10", {"period": 10.0}), ("noise", "15", {"noise": 15.0}), ("blur", "3", {"blur": 3.0}),
           ("polarity", "bright", {"polarity": "bright"}), ("background", "projected", {"background": "projected"}),
           ("colour", "orange on grey-green", {"colour": True, "background": "clutter"})]
    combinations = [
        ("headfixed T8 + empty 5", {"motion": "headfixed", "period": 8.0, "empty_start": 5}),
        ("headfixed T8 + length 300", {"motion": "headfixed", "period": 8.0, "length": 300.0}),
        ("length 300 + T8", {"length": 300.0, "period": 8.0}),
        ("walls + empty 5", {"background": "walls", "empty_start": 5}),
        ("faint 0.25 + noise 8", {"faint": 0.25, "noise": 8.0}),
        ("faint 0.25 + jpeg q50", {"faint": 0.25, "container": "jpg", "quality": 50}),
        ("grainy + faint 0.25", {"background": "grainy", "faint": 0.25}),
        ("headfixed T8 + faint 0.25", {"motion": "headfixed", "period": 8.0, "faint": 0.25}),
    ]
    cells = one_factor_cells("larva", larva, frames) + one_factor_cells("worm", worm, frames) + \
        one_factor_cells("eel", eel, frames) + one_factor_cells("arm", arm, frames)
    default = default_recording("larva", frames)
    cells += [Cell("larva-combo-" + label.replace(" + ", "+").replace(" ", "_"), "combination", label,
                   replace(default, **change)) for label, change in combinations]
    return cells


def describe(rec: Recording) -> dict:
    """The recording's fields as plain values (for a table or a JSON record)."""
    return asdict(rec)
