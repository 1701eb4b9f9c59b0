"""Short recordings with ground truth, crossed with the ways real recordings differ (issue 27's grid).

A :class:`Recording` says everything that makes one clip: a base body (``larva``: a head with two
dark eyes, a trunk and a tail whose contrast fades to ``faint`` of the head's; ``worm``: uniform
width, round ends alike, crawling along its own wavy track; ``eel``: long, slightly tapered,
undulating; ``arm``: tapered, its thick end fixed, bending), its size and motion, the look of the
frames (noise, blur, light, background, polarity, colour) and the file it is written as (an image
folder of PNG or JPEG, or a video). :func:`grid` crosses each base body's default recording with one
change at a time (and a few combinations); a :class:`Cell` names one such recording.

Frames are rendered one at a time (:func:`frames`), deterministically from the recording's seed:
the body's silhouette comes from :func:`sss.synth.render.body_coverage`, the illumination gradient and
smooth texture from :mod:`sss.synth.render`'s layers; this module adds what that renderer lacks: a
contrast that varies along the body (the fading tail, eyes darker than the head), a body darker
along its midline than at its edges, backgrounds with features under the body (grain, agar tracks,
chamber lines, dark walls, a dish's rim, clutter), light that changes per frame (flicker, a moving
projected grating), colour, interlacing and dithering.

:func:`truth` gives per frame the true centreline (head, or the arm's fixed end, first), its half-width,
whether the whole body is in view and its length; :func:`measure_faint_contrast` reads the written file
back and measures, per frame, the faint part's contrast in noise sigmas (the noise being what the file
holds beyond the noiseless rendering: the camera's noise and what the encoder leaves).
:func:`score_run` scores a run of ``sss`` against that truth, :func:`run_cell` does all of it for one
cell and the threshold methods asked for.

Coordinates are pixels (x, y), y down, pixel ``img[r, c]`` centred at (c, r) (docs/formats.md).

The package's submodules (each name is re-exported here, so ``from sss.synth import variations as v``
and ``v.<name>`` work for all of them):

- :mod:`.recording`: :class:`Recording`, :class:`Cell`, :class:`Pose`, the constants (:data:`M`, the grey
  levels, :data:`FAINT_PART`, the bases, backgrounds and containers), the frame's layout, the paths a
  free body follows, its half-width and contrast profiles, its shape and :func:`pose`.
- :mod:`.clip`: the silhouette (:func:`body_alpha`), floors and backgrounds, the light, the clean and
  the recorded frames (:func:`frames`), writing the clip (:func:`write_recording`) and reading it back.
- :mod:`.scoring`: :func:`truth`, :func:`measure_faint_contrast`, :func:`frame_score`, :func:`score_run`,
  :func:`run_sss`, :func:`run_cell` and :func:`meets_criteria`.
- :mod:`.cells`: the grid: :func:`default_recording`, :func:`one_factor_cells`, :func:`grid`, :func:`describe`.
"""
from __future__ import annotations

from .cells import default_recording, describe, grid, one_factor_cells
from .clip import (BAYER, _agar_tracks, _blurred_noise, _clutter, _read_only, body_alpha, clean_frame,
                   floor_layers, frames, light_of, read_back, recorded_frame, style_of, write_recording)
from .recording import (BACKGROUNDS, BASE_DEFAULTS, BASES, BRIGHT_FLOOR, BRIGHT_INK, CONTAINERS, EDGE_SHADE,
                        FAINT_PART, FLOOR, FPS, GREY_GREEN, HEAD, INK, M, ORANGE, Cell, Pose, Recording,
                        along_track, arena_size, body_shape, contrast_profile, dish_radius, ellipse_track,
                        frame_layout, leaving_track, path_margin, pose, radius_profile, resample, track_of,
                        wall_width)
from .scoring import (MAX_ERROR, MIN_LENGTH, _bilinear, _median_in_view, asked_sigmas, faint_samples,
                      flag_reasons, frame_score, in_view, measure_faint_contrast, meets_criteria, run_cell,
                      run_sss, score_run, truth)

__all__ = [
    # recording
    "M", "FLOOR", "INK", "HEAD", "BRIGHT_FLOOR", "BRIGHT_INK", "EDGE_SHADE", "FAINT_PART", "ORANGE",
    "GREY_GREEN", "FPS", "BASES", "BACKGROUNDS", "CONTAINERS", "BASE_DEFAULTS", "Recording", "Cell", "Pose",
    "arena_size", "frame_layout", "wall_width", "path_margin", "dish_radius", "ellipse_track",
    "leaving_track", "resample", "along_track", "track_of", "radius_profile", "contrast_profile",
    "body_shape", "pose",
    # clip
    "body_alpha", "style_of", "_blurred_noise", "_agar_tracks", "_clutter", "floor_layers", "_read_only",
    "light_of", "clean_frame", "BAYER", "recorded_frame", "frames", "write_recording", "read_back",
    # scoring
    "in_view", "truth", "faint_samples", "_bilinear", "measure_faint_contrast", "asked_sigmas",
    "MAX_ERROR", "MIN_LENGTH", "frame_score", "score_run", "flag_reasons", "run_sss", "_median_in_view",
    "run_cell", "meets_criteria",
    # cells
    "default_recording", "one_factor_cells", "grid", "describe",
]
