"""Background models: the body is where a frame differs from a background image (a median of frames,
a user's image) or from OpenCV's adaptive mixture model (MOG2)."""
from __future__ import annotations

import cv2
import numpy as np

from ..errors import InputError


class MedianBackground:
    """A background image (the median of frames spread over the video, or a user's image file); the
    body is where a frame differs from it.

    The difference is signed by the body's polarity: a dark body is where the frame is darker than
    the background. So the ghost that a median leaves where the body often sat (the frame brighter
    than the background there) is not taken for the body. Calling gives uint8 with the body bright.
    """

    def __init__(self, frames: list[np.ndarray]):
        if not frames:
            raise InputError("the median background needs at least one frame")
        shapes = {f.shape for f in frames}
        if len(shapes) > 1:
            raise InputError(f"the median background needs frames of one size; the video has {sorted(shapes)}")
        self.image = np.median(np.stack(frames), axis=0).astype(np.int16)

    @classmethod
    def from_file(cls, path, shape) -> "MedianBackground":
        """The background image in file ``path`` (grey, or converted to grey), of frame ``shape`` (H, W)."""
        image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
        if image is None:
            raise InputError(f"cannot read the background image {path} (a png, tif, jpg or bmp file)")
        if image.shape != tuple(shape):
            raise InputError(f"the background image {path} is {image.shape[1]}x{image.shape[0]} px but the frames "
                             f"(after the ROI) are {shape[1]}x{shape[0]}; crop it the same way")
        return cls([image])

    def polarity(self, gray: np.ndarray) -> str:
        """"dark" when the frame's strong differences from the background are mostly darker, else "bright"."""
        difference = gray.astype(np.int16) - self.image
        level = max(cv2.threshold(np.abs(difference).astype(np.uint8), 0, 255,
                                  cv2.THRESH_BINARY | cv2.THRESH_OTSU)[0], 1.0)
        return "dark" if np.count_nonzero(difference < -level) > np.count_nonzero(difference > level) else "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        if gray.shape != self.image.shape:
            raise InputError(f"a frame of {gray.shape[1]}x{gray.shape[0]} px does not match the background "
                             f"({self.image.shape[1]}x{self.image.shape[0]}); all frames must have one size")
        difference = gray.astype(np.int16) - self.image
        if polarity == "dark":
            difference = -difference
        elif polarity != "bright":
            difference = np.abs(difference)
        return np.clip(difference, 0, 255).astype(np.uint8)


class Mog2Background:
    """OpenCV's adaptive Gaussian-mixture background model (MOG2), primed on frames spread over the
    video (else its first outputs are all foreground); the body is bright in its output."""

    def __init__(self, frames: list[np.ndarray], history: int = 500):
        self.model = cv2.createBackgroundSubtractorMOG2(history=history, detectShadows=False)
        for _ in range(3):  # a few passes: a short video still gives the model its background
            for frame in frames:
                self.model.apply(frame, learningRate=-1)

    def polarity(self, gray: np.ndarray) -> str:
        return "bright"

    def __call__(self, gray: np.ndarray, polarity: str = "auto") -> np.ndarray:
        return self.model.apply(gray)
