"""Colours of the figures: a categorical palette that does not repeat within one figure.

``PALETTE`` holds 20 colours: the first ten are matplotlib's tab10 (so one to ten arms keep the
colours of the preview and overlay images), the next ten differ from them in hue or lightness.
Past 20 categories a style also varies the hatch (bars) and the line style (lines), so no two
categories of one figure are drawn alike. Plain hex strings: no matplotlib import (the preview
image of sss.plots.preview uses the same colours in BGR).
"""
from __future__ import annotations

PALETTE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
           "#bcbd22", "#17becf",                                                      # tab10
           "#ffe119", "#000075", "#aaffc3", "#800000", "#dcbeff", "#469990", "#ffd8b1", "#2b3d26",
           "#c2b280", "#f032e6")
HATCHES = ("", "//", "..", "xx", "\\\\", "++", "oo")
LINESTYLES = ("-", "--", ":", "-.")

#: colour of flagged frames (hatched stretches on kymographs and time series, markers)
FLAG_COLOUR = "#000000"
FLAG_HATCH = "////"


def category_style(k: int) -> dict:
    """Colour, hatch and line style of category ``k`` (0-based); distinct for every k."""
    round_ = k // len(PALETTE)
    return {"color": PALETTE[k % len(PALETTE)], "hatch": HATCHES[round_ % len(HATCHES)],
            "ls": LINESTYLES[round_ % len(LINESTYLES)]}


def categorical(n: int) -> list[dict]:
    """Styles of ``n`` categories (:func:`category_style` of 0 .. n - 1)."""
    return [category_style(k) for k in range(n)]


def arm_colour(a: int) -> str:
    """Colour of arm ``a`` (0-based), as in the preview and overlay images."""
    return PALETTE[a % len(PALETTE)]


def bgr(hex_colour: str) -> tuple[int, int, int]:
    """(B, G, R) 0-255 of '#rrggbb' (OpenCV drawing)."""
    r, g, b = (int(hex_colour[i:i + 2], 16) for i in (1, 3, 5))
    return b, g, r


#: PALETTE as matplotlib colour strings (``ARM_COLOURS[a]`` is arm a's colour)
ARM_COLOURS = PALETTE
