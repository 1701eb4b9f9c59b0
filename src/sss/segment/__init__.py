"""Segmentation: from a frame to the body mask Omega_t.

The paper binarises with one threshold. Here the foreground may come from a fixed grey level, Otsu's
or the triangle method, a hysteresis of a strict core and a lenient, noise-based level (faint parts
such as a larval zebrafish's tail stay connected to the body), a local (adaptive) threshold, a colour
range in HSV, a background model, or a mask made by another tool. Include and exclude regions and
morphological opening / closing clean it up. The mask is the connected component that holds the
basal point (else the largest), with holes filled because the method assumes a simply connected body.

One module per family: :mod:`.threshold` (grey levels and polarity), :mod:`.hysteresis` (a strict
core plus its faint parts, and the references that tell when a mask misses part of the body),
:mod:`.background` (background models), :mod:`.regions` (regions, colour, morphology), :mod:`.body`
(the body mask, holes, self-contact) and :mod:`.segmenter` (the state carried between frames).
"""
from .adaptive import adaptive_foreground
from .background import LightBackground, MedianBackground, Mog2Background
from .body import Segmentation, body_mask, bridge_diagonals, fill_holes
from .hysteresis import (
           CORE_BAND,
           FAINT_CONTRAST,
           REFERENCE_SMOOTH,
           faint_extension,
           hysteresis_foreground,
           part_of_a_larger_body,
)
from .levels import body_bright, keep_connected, local_background, robust_stats
from .regions import hsv_mask, morphology, region_mask, remove_colour
from .segmenter import Segmenter
from .threshold import METHODS, auto_polarity, foreground

__all__ = ["CORE_BAND", "FAINT_CONTRAST", "METHODS", "REFERENCE_SMOOTH", "LightBackground", "MedianBackground",
           "Mog2Background", "Segmentation", "Segmenter", "adaptive_foreground", "auto_polarity", "body_bright",
           "body_mask", "bridge_diagonals", "faint_extension", "fill_holes", "foreground", "hsv_mask",
           "hysteresis_foreground",
           "keep_connected", "local_background", "morphology", "part_of_a_larger_body", "region_mask",
           "remove_colour", "robust_stats"]
