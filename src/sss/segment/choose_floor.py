"""``threshold: auto``, first question: is the floor static, so that subtracting it shows what one
frame hides? (The faint end of a larva's tail under a dish's grain.)

A temporal background (:class:`sss.segment.background.TemporalBackground`: the floor seen through
the animals) is a candidate when the video has frames enough to make one and the user asked for no
background. On each decision frame with a body, the strict mask of the frame (hysteresis) and the
strict mask of the frame minus the floor are made, and the floor is chosen when, on at least
MIN_AGREE of the decision frames (and two),

1. the noise the thresholds see drops: the robust spread of the floor's residual (the frame less
   its local background, around the body, at the sensitive candidate's blur) after subtraction is
   at most MAX_NOISE_RATIO of the frame's own (the grain is static, the camera's noise is not), and
2. the subtraction does not eat the body: the subtracted strict mask contains CONTAINED of the
   frame's strict mask (a head-fixed or resting animal is part of its own floor: its mask loses
   the part that never moves, and the floor is refused).

It is asked only when the strict / sensitive rule of :mod:`sss.segment.choose` (on the frames
themselves) chose the sensitive candidate: the faint part the strict mask misses is what a grainy
floor hides. The sensitive candidate then runs on the frames less their floor (:func:`on_floor`).
A recording whose strict mask holds the whole body (the trout, the worms) keeps it as it is.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import cv2
import numpy as np

from ..fields import distance_field
from ..tracking import argmax_in
from .choose import CONTAINED, FLOOR_PRESMOOTH, _in_frame, candidates
from .levels import body_bright, local_background, robust_stats
from .segmenter import Segmenter

#: the floor's noise after subtraction must be at most this fraction of a single frame's
MAX_NOISE_RATIO = 0.7
#: the floor is chosen when it lowers the noise and keeps the body on this fraction of decision frames
MIN_AGREE = 0.75
#: px around the body's box in which the floor's noise is measured
NOISE_MARGIN = 40
#: closing, px, of the sensitive mask on the frames less their floor (see :func:`on_floor`)
FLOOR_CLOSING = 5


@dataclass
class FloorEvidence:
    """One decision frame: the floor's residual noise before and after subtraction (grey levels, at
    the sensitive blur), their ratio, the fraction of the frame's strict mask inside the subtracted
    one, and whether this frame speaks for the floor."""

    frame: int
    noise_frame: float
    noise_subtracted: float
    noise_ratio: float
    contained: float
    agrees: bool

    def summary(self) -> dict:
        return {k: (round(v, 3) if isinstance(v, float) else v) for k, v in asdict(self).items()}


def with_floor(params, polarity: str):
    """``params`` that subtract the temporal floor (the body's polarity fixed: the floor's side); their
    candidates blur FLOOR_PRESMOOTH (:func:`sss.segment.choose.candidates`): the floor is judged at that
    blur, where the static grain is the noise (unblurred, the camera's own pixel noise is most of it,
    and subtraction cannot lower it)."""
    return replace(params, background="temporal", polarity=polarity)


def on_floor(chosen, polarity: str):
    """The chosen (sensitive) params run on the frames less their floor: blurred FLOOR_PRESMOOTH, and
    gaps narrower than FLOOR_CLOSING px bridged (a larva's tail has a pale stretch two thirds down; on
    the frames less their floor the rest of the tail stands out beyond it)."""
    return replace(with_floor(chosen, polarity), presmooth=max(chosen.presmooth, FLOOR_PRESMOOTH),
                   closing=max(chosen.closing, FLOOR_CLOSING))


def body_polarity(frame: np.ndarray, params) -> str:
    """The body's polarity in ``frame`` as the strict candidate decides it (``params.polarity`` when set)."""
    if params.polarity in ("dark", "bright"):
        return params.polarity
    seg = Segmenter(candidates(params)["hysteresis"])
    seg.segment(*seg.grey(frame))
    return seg.polarity if seg.polarity in ("dark", "bright") else "dark"


def floor_evidence(frame: np.ndarray, index: int, params, floor) -> FloorEvidence | None:
    """The evidence of one frame for the temporal ``floor`` (None: no body in the frame)."""
    strict_params = candidates(params)["hysteresis"]
    subtracted_params = candidates(with_floor(params, floor.fixed_polarity))["hysteresis"]
    strict_params = replace(strict_params, presmooth=subtracted_params.presmooth)  # compared at one blur
    plain = Segmenter(strict_params)
    gray, bgr = plain.grey(frame)
    strict = plain.segment(gray, bgr)
    if strict is None or strict.low_contrast:
        return None
    S = _in_frame(strict, gray.shape)
    sub = Segmenter(subtracted_params, floor.for_presmooth(subtracted_params.presmooth))
    sgray, sbgr = sub.grey(frame)
    found = sub.segment(sgray, sbgr, seed=argmax_in(distance_field(S), S))
    T = _in_frame(found, gray.shape) if found is not None else np.zeros_like(S)
    contained = float(np.count_nonzero(S & T) / max(np.count_nonzero(S), 1))
    noise_frame, noise_sub = _noises(frame, S | T, strict.box, floor, params)
    ratio = noise_sub / max(noise_frame, 1e-6)
    agrees = contained >= CONTAINED and ratio <= MAX_NOISE_RATIO
    return FloorEvidence(index, noise_frame, noise_sub, ratio, contained, bool(agrees))


def _noises(frame, body, box, floor, params) -> tuple[float, float]:
    """(robust spread of the frame's residual, of the subtracted frame's residual) around the body,
    both blurred as the candidates on the subtracted frames blur (FLOOR_PRESMOOTH)."""
    sigma = max(params.presmooth, FLOOR_PRESMOOTH)
    H, W = body.shape
    x0, y0, x1, y1 = box
    X0, Y0 = max(x0 - NOISE_MARGIN, 0), max(y0 - NOISE_MARGIN, 0)
    X1, Y1 = min(x1 + NOISE_MARGIN, W), min(y1 + NOISE_MARGIN, H)
    gray = frame if frame.ndim == 2 else cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    blurred = cv2.GaussianBlur(gray, (0, 0), sigma)
    near = cv2.dilate(body.view(np.uint8), np.ones((9, 9), np.uint8)).view(bool)[Y0:Y1, X0:X1]
    if near.all():
        return 1.0, 1.0
    out = []
    for image, polarity in ((blurred, floor.fixed_polarity),
                            (floor.for_presmooth(sigma)(blurred, floor.fixed_polarity), "bright")):
        bright = body_bright(image[Y0:Y1, X0:X1], polarity, 0.5).astype(np.float32)
        level, _ = robust_stats(bright, ~near)
        residual = bright - local_background(bright, near, level, scale=8.0)
        out.append(robust_stats(residual, ~near)[1])
    return float(out[0]), float(out[1])


def choose_floor(evidence: list[FloorEvidence]) -> tuple[bool, dict]:
    """(subtract the floor?, the record of the decision)."""
    agree = sum(e.agrees for e in evidence)
    use = bool(evidence) and agree >= max(2, MIN_AGREE * len(evidence))
    record = {"chosen": "temporal" if use else "none", "frames": [e.frame for e in evidence],
              "evidence": [e.summary() for e in evidence],
              "rule": f"the floor's noise after subtraction <= {MAX_NOISE_RATIO:g} of the frame's and the subtracted "
                      f"strict mask holds >= {CONTAINED:.0%} of the frame's, on >= {MIN_AGREE:.0%} of the decision "
                      "frames (and two)"}
    return use, record
