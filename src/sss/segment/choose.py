"""``threshold: auto``: the segmentation that holds the whole body, chosen per video from the masks.

Two candidates: the strict one (``hysteresis``: a core and its faint parts above the background's
noise, which keeps edges tight) and a sensitive one (``adaptive`` on a lightly blurred frame at half
the noise sigmas: a local threshold that joins a grainy, transparent tail). On each of the
decision frames with a body (spread over the recording) both masks are made, and the sensitive one is evidence that the strict one misses
part of the body when

1. it contains the strict mask (at least CONTAINED of its pixels),
2. it continues the body beyond an end of the strict mask's longest path, along the body (the
   geodesic reach past that end is more than ``max_extension`` of the strict body's length), and
3. what it adds stands out from the background around it by at least EXTENSION_SIGMAS robust
   standard deviations of that background's noise, on the sensitive candidate's own blurred frame
   (a tail, not a halo of noise).

A frame where the strict mask holds no body at all is evidence that it misses the whole body when the
sensitive mask finds one longer than epsilon that stands out from its local floor by twice the noise
sigmas (the strict core's bar, which it applies to the whole frame's spread: a strong gradient of light
or a projected pattern widens that spread until no core is left, and the pixels around the body vary
with the pattern too, so the floor's smooth level is taken out before its noise is measured).

The sensitive segmentation is chosen when the strict mask misses part of the body on half the decision
frames (and on two of them); else the strict one. The
choice depends only on what the masks say about the body, never on how many frames end up flagged,
and ``sss inspect`` marks the row this rule picks, so the sheet and the run never disagree.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import cv2
import numpy as np

from ..fields import distance_field, travel_time
from ..endpoints import argmax_in
from ..params import SkeletonParams
from .background import MedianBackground
from .levels import body_bright, local_background, robust_stats
from .segmenter import Segmenter

#: the strict mask must lie inside the sensitive one for this fraction of its pixels
CONTAINED = 0.8
#: what the sensitive mask adds must stand out from the background by this many noise sigmas
EXTENSION_SIGMAS = 2.0
#: blur, px, of the sensitive candidate (joins a dithered or grainy faint tail)
SENSITIVE_PRESMOOTH = 1.5
#: blur, px, of both candidates on frames less their temporal floor (``background: temporal``): the
#: camera's white noise is what remains, and a thin tail's pale stretch joins up at this blur (on the
#: dish, 1.5 px left the resting larva's tail cut at a pale stretch on 2 of its 3 reference frames)
FLOOR_PRESMOOTH = 2.0
#: frames the decision is made on, spread over the whole recording (those with a body count): a
#: moving pattern that cuts a head-fixed larva's tail on some stretches and not others (7 of 14 frames
#: with a body) is seen; the recording's first 80 frames showed it on none of 5
DECISION_FRAMES = 16
#: the sensitive candidate is chosen when the strict mask misses part of the body on at least this
#: fraction of the decision frames, and on two of them (one for a single image). A quarter chose the
#: adaptive threshold for the paper's trout GIF on 2 of 8 frames (its inpainted line and the
#: cylinder's wake), which then flags a third of the video faint_extension; the larvae miss on 6 and
#: 8 of 8
MIN_MISSING = 0.5
#: where the default window split a body's sensitive mask, the window is widened to this many of the
#: body's greatest half-widths (a default ``adaptive_block`` only): 51 px is 7.2 of the free larva's
#: 7.1 px, the widest body split by none of its frames. A wider body gets a window wider in proportion,
#: so that as much floor surrounds its widest part at any scale: at twice the larva's size the 51 px
#: window hollowed its head between the eyes and split it from the trunk (the sensitive mask's
#: evidence on 2 of 12 decision frames against 9 of 12 at its own size; 81 px, 10 of 12)
BLOCK_HALF_WIDTHS = 7.0


def candidates(params) -> dict:
    """{name: SkeletonParams} of the two candidates for ``params`` (whose threshold is "auto")."""
    if params.background == "temporal":
        # on frames less their static floor both candidates blur FLOOR_PRESMOOTH: what remains of the
        # floor is the camera's pixel noise, in which a thin tail breaks up unblurred
        params = replace(params, presmooth=max(params.presmooth, FLOOR_PRESMOOTH))
    return {"hysteresis": replace(params, threshold="hysteresis"),
            "adaptive": replace(params, threshold="adaptive", presmooth=max(params.presmooth, SENSITIVE_PRESMOOTH),
                                noise_sigmas=params.noise_sigmas / 2)}


@dataclass
class Evidence:
    """What the two masks of one frame say: the strict body's geodesic length, how far the sensitive
    mask reaches beyond its ends (px), the fraction of the strict mask inside the sensitive one, and
    the contrast of what the sensitive mask adds, in noise sigmas."""

    frame: int
    strict_length: float
    reach_beyond: float
    contained: float
    extension_sigmas: float
    misses_body: bool
    block: int = 0  # px: the sensitive candidate's adaptive window on this frame (0: none measured)

    def summary(self) -> dict:
        return {k: (round(v, 2) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def frame_evidence(frame: np.ndarray, index: int, params, background=None, spread=None) -> Evidence | None:
    """The evidence of one frame (grey or BGR), or None when the strict segmentation finds no body
    that stands out or none longer than epsilon (a blank frame, a speck, a body coming into view).
    ``spread``: the :class:`SpreadMasks` of the recording, to tell a body from the scene's static
    structure where the strict mask holds none (:func:`_missed_whole`)."""
    cands = candidates(params)
    strict_seg = Segmenter(cands["hysteresis"], matched(background, cands["hysteresis"]))
    gray, bgr = strict_seg.grey(frame)
    strict = strict_seg.segment(gray, bgr)
    sensitive_seg = Segmenter(cands["adaptive"], matched(background, cands["adaptive"]))
    if strict is None or strict.low_contrast:
        return _missed_whole(frame, index, params, sensitive_seg, spread)
    S = in_frame(strict, gray.shape)
    length, end_a, end_b = longest_path(S)
    if length < params.epsilon:
        return None
    D = distance_field(S)
    seed, block = argmax_in(D, S), cands["adaptive"].adaptive_block
    smooth, sbgr = sensitive_seg.grey(frame)
    sensitive = sensitive_seg.segment(smooth, sbgr, seed=seed)
    wider = body_block(params, float(D.max()))
    if wider != block and _split(sensitive, S):
        block = wider
        sensitive_seg = Segmenter(replace(cands["adaptive"], adaptive_block=block), sensitive_seg.background)
        sensitive = sensitive_seg.segment(smooth, sbgr, seed=seed)
    if sensitive is None:
        return Evidence(index, length, 0.0, 0.0, 0.0, False, block)
    A = in_frame(sensitive, gray.shape) | S
    contained = float(np.count_nonzero(S & A) / max(np.count_nonzero(S), 1))
    reach = _reach_beyond(A, end_a, end_b)
    subtracted = isinstance(sensitive_seg.background, MedianBackground)
    if subtracted:  # the contrast the sensitive threshold saw: the frame less its background
        smooth = sensitive_seg.background(smooth, sensitive_seg.polarity)
    sigmas = _extension_sigmas(smooth, S, A, "bright" if subtracted else strict_seg.polarity)
    misses = contained >= CONTAINED and reach > params.max_extension * length and sigmas >= EXTENSION_SIGMAS
    return Evidence(index, length, reach, contained, sigmas, bool(misses), block)


def _split(sensitive, S) -> bool:
    """Whether the sensitive mask ``sensitive`` (a Segmentation, or None) holds less than CONTAINED of
    the strict mask ``S`` (bool, the frame's size): its window was too narrow for the body, and its
    local level, set by the body itself, hollowed it (a wide head between its eyes, split from the
    trunk)."""
    if sensitive is None:
        return True
    return np.count_nonzero(in_frame(sensitive, S.shape) & S) < CONTAINED * np.count_nonzero(S)


def body_block(params, half_width: float) -> int:
    """The sensitive candidate's adaptive window, px (odd), for a body whose greatest half-width is
    ``half_width`` px and whose mask the default window split (:func:`_split`): ``params.adaptive_block``,
    widened to BLOCK_HALF_WIDTHS of the half-width where the body is wider than that allows and the block
    was left at its default (a user's is the user's)."""
    block = params.adaptive_block
    if block != SkeletonParams.adaptive_block:
        return block
    return max(block, _odd(int(np.ceil(BLOCK_HALF_WIDTHS * half_width))))


def decided_block(params, evidence: list) -> int:
    """The adaptive window the run's sensitive candidate uses: the median of the decision frames'
    (:func:`body_block`), odd; ``params.adaptive_block`` where no frame measured one."""
    blocks = [e.block for e in evidence if e.block]
    if not blocks:
        return params.adaptive_block
    return _odd(int(np.median(blocks)))


def _odd(n: int) -> int:
    """``n``, or the next odd number (an adaptive window's side)."""
    return n if n % 2 else n + 1


def _missed_whole(frame, index: int, params, sensitive_seg, spread=None) -> Evidence | None:
    """The evidence of a frame where the strict mask holds no body: that it misses the whole body
    when the sensitive mask finds one longer than epsilon that stands out from its local floor by 2
    ``noise_sigmas`` (what the strict core asks of the whole frame's spread, which a gradient of light
    or a projected pattern widens: :func:`sss.segment.hysteresis.hysteresis_foreground`) and is no
    static part of the scene (:func:`_static`); else None (no body)."""
    smooth, sbgr = sensitive_seg.grey(frame)
    sensitive = sensitive_seg.segment(smooth, sbgr)
    if sensitive is None:
        return None
    A = in_frame(sensitive, smooth.shape)
    sigmas = _body_sigmas(smooth, A, sensitive_seg.polarity)
    if not sigmas >= 2 * params.noise_sigmas or (spread is not None and _static(A, spread.masks(index))):
        return None
    length = longest_path(A)[0]
    if length < params.epsilon:
        return None
    return Evidence(index, 0.0, length, 1.0, sigmas, True)


def _static(A, others: list) -> bool:
    """Whether the body A is the scene's, not an animal's: every one of the ``others`` masks (of frames
    spread over the recording) holds it again, in the same place (overlapping it by half its pixels or
    more: a dish's wall, a drawn line); an animal moves off its place, or changes its shape, somewhere
    in a recording."""
    for B in others:
        if B is None or np.count_nonzero(A & B) < 0.5 * np.count_nonzero(A | B):
            return False
    return bool(others)


class SpreadMasks:
    """The sensitive candidate's masks of a few frames spread over the recording ((index, frame)
    pairs), each made once, when first asked for, and on its own (no search window or polarity carried
    from another frame): what :func:`_static` looks for a body in again."""

    def __init__(self, frames, params, background=None, count: int = 3):
        self.frames, self.count, self.made = list(frames), count, {}
        sensitive = candidates(params)["adaptive"]
        self.params, self.background = sensitive, matched(background, sensitive)

    def masks(self, index: int) -> list:
        """The masks (None: no body) of the first ``count`` frames that are not frame ``index``."""
        return [self._mask(j, frame) for j, frame in [(j, f) for j, f in self.frames if j != index][:self.count]]

    def _mask(self, index: int, frame):
        if index not in self.made:
            segmenter = Segmenter(self.params, self.background)
            smooth, bgr = segmenter.grey(frame)
            seg = segmenter.segment(smooth, bgr)
            self.made[index] = None if seg is None else in_frame(seg, smooth.shape)
        return self.made[index]


def matched(background, params):
    """``background`` for frames blurred as ``params`` blurs them (a median, temporal or image
    background follows the blur; MOG2 learns from the frames it is given)."""
    return background.for_presmooth(params.presmooth) if hasattr(background, "for_presmooth") else background


def _chosen(missing: int, frames: int) -> str:
    """The candidate the rule takes when the sensitive mask misses body on ``missing`` of ``frames``."""
    return "adaptive" if missing and missing >= max(min(2, frames), MIN_MISSING * frames) else "hysteresis"


def decided(evidence: list[Evidence], more: int) -> bool:
    """Whether ``more`` further decision frames could not change the choice on ``evidence`` (so the
    decision stops early with the same outcome: a clear case needs 5 or 6 frames, not 8)."""
    missing, frames = sum(e.misses_body for e in evidence), len(evidence)
    outcomes = {_chosen(missing + x, frames + r) for r in range(more + 1) for x in range(r + 1)}
    return len(outcomes) == 1


def choose(params, evidence: list[Evidence]) -> tuple:
    """(the chosen SkeletonParams, a record of the choice and its evidence for ``params``)."""
    name = _chosen(sum(e.misses_body for e in evidence), len(evidence))
    record = {"chosen": name, "frames": [e.frame for e in evidence],
              "evidence": [e.summary() for e in evidence],
              "rule": "sensitive mask contains the strict one and continues the body beyond an end by more than "
                      f"max_extension, at >= {EXTENSION_SIGMAS:g} noise sigmas, on >= {MIN_MISSING:.0%} of the "
                      "decision frames (and two)"}
    block = decided_block(params, evidence)
    record["adaptive_block"] = block
    return replace(candidates(replace(params, adaptive_block=block))[name], second_look=name == "hysteresis"), record


def in_frame(seg, shape) -> np.ndarray:
    """The mask of ``seg`` as a bool array the size of the frame."""
    out = np.zeros(shape, bool)
    x0, y0, x1, y1 = seg.box
    out[y0:y1, x0:x1] = seg.mask
    return out


def _crop(mask, *others, grow: int = 4):
    """``mask`` and ``others`` cropped to the mask's box plus ``grow`` px, and the box's corner (x, y)."""
    ys, xs = np.nonzero(mask)
    H, W = mask.shape
    y0, y1 = max(ys.min() - grow, 0), min(ys.max() + grow + 1, H)
    x0, x1 = max(xs.min() - grow, 0), min(xs.max() + grow + 1, W)
    return [a[y0:y1, x0:x1] for a in (mask,) + others], np.array([x0, y0], float)


def longest_path(mask) -> tuple[float, np.ndarray, np.ndarray]:
    """(geodesic length px, end a, end b (x, y) in frame px) of the longest path through ``mask``:
    the farthest point (at unit speed) from the deepest point, and the farthest point from that."""
    (m,), corner = _crop(mask)
    D = distance_field(m)
    end_a = argmax_in(travel_time(m, D, argmax_in(D, m), 0.0), m)
    T = travel_time(m, D, end_a, 0.0)
    end_b = argmax_in(T, m)
    return float(np.nanmax(T)), end_a + corner, end_b + corner


def _reach_beyond(A, end_a, end_b) -> float:
    """How far (px, geodesically, inside ``A``) the mask reaches beyond either end of the strict
    body's longest path a-b: from a, the farthest point of A less the way to b; and the same from b."""
    (m,), corner = _crop(A)
    D = distance_field(m)
    reach = 0.0
    for start, other in ((end_a, end_b), (end_b, end_a)):
        T = travel_time(m, D, start - corner, 0.0)
        x, y = np.clip(np.round(other - corner).astype(int), 0, np.array(m.shape[::-1]) - 1)
        if np.isfinite(T[y, x]):
            reach = max(reach, float(np.nanmax(T)) - float(T[y, x]))
    return reach


def _extension_sigmas(smooth, S, A, polarity) -> float:
    """Contrast of what A adds to S (away from S's edge) over the local background, in robust standard
    deviations of the background's noise around A, on the grey frame ``smooth`` (the body made
    bright; the background follows uneven light: :func:`sss.segment.levels.local_background`)."""
    (s, a, image), _ = _crop(S, A, smooth, grow=16)
    added = a & ~cv2.dilate(s.view(np.uint8), np.ones((9, 9), np.uint8)).view(bool)
    return _over_local_floor(image, a, added, polarity)


def _body_sigmas(smooth, A, polarity) -> float:
    """Contrast of the whole body A over its local background, as :func:`_extension_sigmas` measures it
    (the floor's structure larger than the body, a gradient or a projected pattern, is no noise)."""
    (a, image), _ = _crop(A, smooth, grow=16)
    return _over_local_floor(image, a, a, polarity)


def _over_local_floor(image, a, part, polarity) -> float:
    """Contrast of ``part`` of the body ``a`` over the background around ``a`` less its smooth local
    level, in robust standard deviations of that background's noise (0 when either is too small)."""
    bright = body_bright(image, polarity if polarity in ("dark", "bright") else "dark", 0.5).astype(np.float32)
    near_a = cv2.dilate(a.view(np.uint8), np.ones((5, 5), np.uint8)).view(bool)
    ring = cv2.dilate(a.view(np.uint8), np.ones((17, 17), np.uint8)).view(bool) & ~near_a
    if part.sum() < 5 or ring.sum() < 16:
        return 0.0
    level, _ = robust_stats(bright, ring)
    residual = bright - local_background(bright, near_a, level, scale=8.0)
    noise_level, noise = robust_stats(residual, ring)
    return float((np.median(residual[part]) - noise_level) / noise)


class AutoSegmenter:
    """A :class:`Segmenter` for ``threshold: auto`` used frame by frame (the Python API; the video
    driver decides on several frames before it starts, :func:`sss.run.driver.resolve_threshold`):
    the strict candidate until the first frame with a body, the choice of that frame's evidence
    from then on. ``choice`` is the record of :func:`choose` (None while undecided)."""

    def __init__(self, params, background=None):
        self.auto_params, self.background = params, background
        self.inner = Segmenter(candidates(params)["hysteresis"], background)
        self.choice, self.seen = None, 0

    def __getattr__(self, name):  # everything else is the chosen segmenter's
        return getattr(self.inner, name)

    def grey(self, frame: np.ndarray):
        if self.choice is None:
            evidence = frame_evidence(frame, self.seen, self.auto_params, self.background)
            if evidence is not None:
                chosen, self.choice = choose(self.auto_params, [evidence])
                self.inner = Segmenter(chosen, self.background)
        self.seen += 1
        return self.inner.grey(frame)


def sensitive_segmenter(params, background=None) -> Segmenter | None:
    """The sensitive candidate's segmenter for resolved ``params`` whose ``second_look`` is set
    (``threshold: auto`` chose the strict mask), else None."""
    if not params.second_look:
        return None
    sensitive = candidates(replace(params, second_look=False))["adaptive"]
    return Segmenter(sensitive, matched(background, sensitive))


def chooses(params) -> bool:
    """``params`` leave the threshold to this module: ``threshold: auto``, and the mask comes from a
    threshold (not a colour range or external masks, which have no threshold to choose)."""
    return params.threshold == "auto" and params.colour_range is None and params.masks is None


def make_segmenter(params, background=None):
    """The segmenter of ``params``: :class:`AutoSegmenter` when :func:`chooses`, else a :class:`Segmenter`."""
    return AutoSegmenter(params, background) if chooses(params) else Segmenter(params, background)
