"""A user's corrections of a run, as data: parsed and validated here, applied by
:mod:`sss.run.corrected`.

A corrections file (YAML) is a list of entries, each one of

- ``flip: [start, stop]``: swap head and tail on frames start..stop (both included): each curve is
  reversed and the basal point and the tip trade places (one-arm, end-to-end bodies);
- ``restart: {frame: N, basal: [x, y], tips: [[x, y], ...]}``: track on from these points from frame
  N (a new tracker starts there, one tip per arm);
- ``drop: [start, stop]``: frames start..stop (both included) are flagged ``dropped_by_user`` and
  their curves are NaN.

A mapping ``{flip: ..., restart: ..., drop: ...}`` whose values are one entry or a list of them is
read the same way. In a run of several animals a flip or a drop names its animal (1-based, as in
frames.csv): ``{drop: [64, 79], animal: 3}``; a restart there is not possible (the animals are
tracked together). Frame numbers are the video's (those of frames.csv). Every problem is an
:class:`sss.errors.InputError` that names the entry and what is wrong with it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError
from .result import FrameResult

KINDS = ("flip", "restart", "drop")
#: the reason of a frame the user dropped
DROPPED = "dropped_by_user"


@dataclass(frozen=True)
class Restart:
    frame: int
    basal: tuple[float, float]
    tips: tuple[tuple[float, float], ...]

    def points(self) -> dict:
        """The start points as :class:`sss.params.SkeletonParams` keys."""
        return {"basal": self.basal, "tips": [tuple(t) for t in self.tips]}


@dataclass(frozen=True)
class Corrections:
    """Validated corrections: ``flips`` and ``drops`` as inclusive (start, stop) frame ranges,
    ``restarts`` sorted by frame."""

    flips: tuple[tuple[int, int], ...] = ()
    restarts: tuple[Restart, ...] = ()
    drops: tuple[tuple[int, int], ...] = ()
    origin: str = field(default="corrections", compare=False)
    #: (animal, its corrections) for the entries that name an animal, by animal
    animals: tuple[tuple[int, "Corrections"], ...] = ()

    def __bool__(self) -> bool:
        return bool(self.flips or self.restarts or self.drops or self.animals)

    def entries(self) -> list[dict]:
        """The canonical list of entries (what a corrections file holds; copied into ``params``)."""
        out = [{"flip": list(r)} for r in self.flips]
        out += [{"restart": {"frame": r.frame, "basal": list(r.basal), "tips": [list(t) for t in r.tips]}}
                for r in self.restarts]
        out += [{"drop": list(r)} for r in self.drops]
        return out + [{**e, "animal": k} for k, c in self.animals for e in c.entries()]

    def of_animal(self, animal: int) -> "Corrections":
        """The corrections of one animal of a several-animal run (empty if it has none)."""
        return dict(self.animals).get(animal, Corrections(origin=self.origin))

    def check_animals(self, animals: int) -> None:
        """Raise InputError when the entries do not fit a run of ``animals`` animals: an entry without an
        animal in a run of several, or one naming an animal the run does not have (or several
        animals' entries for a one-body run)."""
        if animals > 1 and (self.flips or self.restarts or self.drops):
            kind, value = next(iter(self.entries()[0].items()))
            raise InputError(f"{self.origin}: {kind}: {value!r}: this run has {animals} animals; say which one "
                             f"(e.g. {{{kind}: {value!r}, animal: 1}})")
        for k, _ in self.animals:
            if animals == 1 or k > animals:
                raise InputError(f"{self.origin}: animal: {k}: this run has {animals} animal(s)"
                                 + (" (leave animal out for a one-body run)" if animals == 1 else ""))

    def flipped(self, index: int) -> bool:
        return any(a <= index <= b for a, b in self.flips)

    def dropped(self, index: int) -> bool:
        return any(a <= index <= b for a, b in self.drops)

    def apply(self, index: int, result: FrameResult) -> FrameResult:
        """``result`` of frame ``index`` with the flips and drops applied (a new FrameResult)."""
        points, basal, tips = np.asarray(result.points), np.asarray(result.basal), np.asarray(result.tips)
        reasons = [list(r) for r in result.reasons]
        if self.dropped(index):
            points, basal, tips = np.full_like(points, np.nan), np.full_like(basal, np.nan), np.full_like(tips, np.nan)
            reasons = [r + [DROPPED] for r in reasons]
        elif self.flipped(index):
            points, basal, tips = points[:, ::-1].copy(), tips[0].copy(), basal[None].copy()
        return FrameResult(points, basal, tips, reasons, result.lengths, result.mask_area, result.ms)

    def stretches(self, start: int, stop: int) -> list[tuple[int, int, Restart | None]]:
        """Consecutive [a, b) ranges covering [start, stop), split at each restart: (a, b, the
        restart that starts it, or None for the run's own start)."""
        cuts = [r for r in self.restarts if start <= r.frame < stop]
        out, a, first = [], start, None
        if cuts and cuts[0].frame == start:
            first, cuts = cuts[0], cuts[1:]
        for r in cuts:
            out.append((a, r.frame, first))
            a, first = r.frame, r
        return out + [(a, stop, first)]

    def check_run(self, arms: int, start: int, stop: int | None, size: tuple[int, int] | None = None) -> None:
        """Raise InputError when an entry does not fit the run: a frame outside [start, stop) (stop
        None: unknown), a restart with the wrong number of tips or points outside the frame
        ``size`` (W, H), a flip on a body with several arms."""
        last = None if stop is None else stop - 1
        span = f"{start}..{last}" if last is not None else f"{start}.."

        def outside(frame):
            return frame < start or (last is not None and frame > last)

        for a, b in self.flips:
            if arms != 1:
                raise InputError(f"{self.origin}: flip: [{a}, {b}]: flip swaps head and tail of a one-arm body; "
                                 f"this run has {arms} arms")
        for kind, ranges in (("flip", self.flips), ("drop", self.drops)):
            for a, b in ranges:
                if outside(a) or outside(b):
                    raise InputError(f"{self.origin}: {kind}: [{a}, {b}]: frame {a if outside(a) else b} is "
                                     f"outside the run's frames {span}")
        for r in self.restarts:
            line = f"{self.origin}: restart at frame {r.frame}"
            if outside(r.frame):
                raise InputError(f"{line}: the frame is outside the run's frames {span}")
            if len(r.tips) != arms:
                raise InputError(f"{line}: {len(r.tips)} tip(s) given, the run has {arms} arm(s) (one tip each)")
            if size is not None:
                w, h = size
                for label, (x, y) in [("basal", r.basal)] + [(f"tips[{i}]", t) for i, t in enumerate(r.tips)]:
                    if not (0 <= x <= w - 1 and 0 <= y <= h - 1):
                        raise InputError(f"{line}: {label} = [{x:g}, {y:g}] lies outside the frame ({w} x {h} px)")


def load_corrections(source, origin: str | None = None) -> Corrections:
    """Corrections from ``source``: a YAML file's path, the entries themselves (a list or a mapping,
    e.g. a config's inline ``corrections:``) or None (no corrections)."""
    if source is None:
        return Corrections()
    if isinstance(source, (str, Path)):
        import yaml

        path = Path(source)
        try:
            entries = yaml.safe_load(path.read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputError(f"corrections file {path}: cannot be read ({exc.strerror or exc})") from None
        except (yaml.YAMLError, UnicodeDecodeError) as exc:
            raise InputError(f"corrections file {path}: not YAML ({str(exc).splitlines()[0]})") from None
        return parse_corrections(entries, origin or f"corrections file {path}")
    return parse_corrections(source, origin or "corrections")


def parse_corrections(entries, origin: str = "corrections") -> Corrections:
    """Validate ``entries`` (see the module docstring) into :class:`Corrections`."""
    if entries is None:
        return Corrections(origin=origin)
    if isinstance(entries, dict):
        unknown = sorted(set(map(str, entries)) - set(KINDS))
        if unknown:
            raise InputError(f"{origin}: unknown kind {unknown[0]!r}; each entry is one of {', '.join(KINDS)}")
        entries = [{kind: one} for kind in KINDS if kind in entries for one in _several(kind, entries[kind])]
    if not isinstance(entries, list):
        raise InputError(f"{origin}: expected a list of entries (- flip: [a, b], - restart: {{...}}, "
                         f"- drop: [a, b]), got {entries!r}")
    by_animal: dict[int | None, list] = {}
    for k, entry in enumerate(entries, 1):
        where = f"{origin}, entry {k}"
        animal = entry.get("animal") if isinstance(entry, dict) else None
        kinds = [key for key in entry if key != "animal"] if isinstance(entry, dict) else []
        if len(kinds) != 1 or kinds[0] not in KINDS:
            raise InputError(f"{where} ({entry!r}): each entry has exactly one key, one of {', '.join(KINDS)} "
                             "(and animal: N in a run of several animals)")
        kind, value = kinds[0], entry[kinds[0]]
        where = f"{where} ({kind}: {value!r})"
        if animal is not None and (not _integer(animal) or animal < 1):
            raise InputError(f"{where}: animal = {animal!r} is not an animal's number (1, 2, ..)")
        if animal is not None and kind == "restart":
            raise InputError(f"{where}: a restart cannot name an animal (the animals are tracked together); "
                             "drop the stretch, or run that animal alone with --include around it")
        by_animal.setdefault(None if animal is None else int(animal), []).append((where, kind, value))
    own = _validated(by_animal.pop(None, []), origin)
    animals = tuple((k, _validated(v, f"{origin}, animal {k}")) for k, v in sorted(by_animal.items()))
    return Corrections(own.flips, own.restarts, own.drops, origin, animals)


def _validated(entries: list[tuple], origin: str) -> Corrections:
    """Corrections of one body from its entries, (where, kind, value) each."""
    flips, restarts, drops = [], [], []
    for where, kind, value in entries:
        if kind == "restart":
            restarts.append(_restart(value, where))
        else:
            (flips if kind == "flip" else drops).append(_range(value, where))
    restarts.sort(key=lambda r: r.frame)
    for a, b in zip(restarts, restarts[1:]):
        if a.frame == b.frame:
            raise InputError(f"{origin}: two restarts at frame {a.frame}; give one")
    ordered = sorted(flips)
    for a, b in zip(ordered, ordered[1:]):
        if b[0] <= a[1]:
            raise InputError(f"{origin}: flip: {list(a)} and flip: {list(b)} overlap (a frame flipped twice "
                             "is not flipped); merge them or split them apart")
    return Corrections(tuple(ordered), tuple(restarts), tuple(sorted(drops)), origin)


def _several(kind, value) -> list:
    """The entries of one kind in the mapping form: one entry, or a list of them."""
    if kind == "restart":
        return value if isinstance(value, list) else [value]
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        return value
    return [value]


def _integer(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _range(value, where) -> tuple[int, int]:
    if not (isinstance(value, (list, tuple)) and len(value) == 2 and all(map(_integer, value))):
        raise InputError(f"{where}: expected [start, stop], two frame numbers (both included)")
    a, b = int(value[0]), int(value[1])
    if a < 0 or b < a:
        raise InputError(f"{where}: start must be 0 or more and stop at least start")
    return a, b


def _point(value, where, label) -> tuple[float, float]:
    if not (isinstance(value, (list, tuple)) and len(value) == 2
            and all(isinstance(v, (int, float, np.number)) and not isinstance(v, bool) for v in value)
            and all(np.isfinite(v) for v in value)):
        raise InputError(f"{where}: {label} = {value!r} is not a point [x, y] (two numbers, px)")
    return float(value[0]), float(value[1])


def _restart(value, where) -> Restart:
    if not isinstance(value, dict):
        raise InputError(f"{where}: expected {{frame: N, basal: [x, y], tips: [[x, y], ...]}}")
    unknown = sorted(set(map(str, value)) - {"frame", "basal", "tips"})
    missing = [k for k in ("frame", "basal", "tips") if k not in value]
    if unknown or missing:
        what = f"unknown key {unknown[0]!r}" if unknown else f"missing {missing[0]!r}"
        raise InputError(f"{where}: {what}; a restart has frame, basal and tips")
    if not _integer(value["frame"]) or value["frame"] < 0:
        raise InputError(f"{where}: frame = {value['frame']!r} is not a frame number")
    tips = value["tips"]
    if not isinstance(tips, list) or not tips:
        raise InputError(f"{where}: tips = {tips!r} is not a list of points [[x, y], ...], one per arm")
    return Restart(int(value["frame"]), _point(value["basal"], where, "basal"),
                   tuple(_point(t, where, f"tips[{i}]") for i, t in enumerate(tips)))


def format_entry(entry: dict) -> str:
    """One entry as the YAML flow line a corrections file takes (``restart: {frame: 136, ...}``;
    ``{drop: [64, 79], animal: 3}`` for one animal of several)."""
    kind, value = next((k, v) for k, v in entry.items() if k != "animal")
    if "animal" in entry:
        return f"{{{kind}: [{value[0]}, {value[1]}], animal: {entry['animal']}}}"
    if kind != "restart":
        return f"{kind}: [{value[0]}, {value[1]}]"

    def pt(p):
        return f"[{p[0]:.1f}, {p[1]:.1f}]"
    return (f"restart: {{frame: {value['frame']}, basal: {pt(value['basal'])}, "
            f"tips: [{', '.join(pt(t) for t in value['tips'])}]}}")
