"""Polylines out of pixel masks, and distances between polylines: the geometry under reading a
drawn curve and comparing it with ours. Points are (x, y) px."""
from __future__ import annotations

import cv2
import numpy as np

from ..curve import arc_length, moving_average


def mask_polyline(mask: np.ndarray, bridge: int = 3, min_pixels: int = 15) -> np.ndarray | None:
    """The drawn line in a bool mask as a polyline float [n, 2] (x, y) px, about 1 px apart, or None.

    Gaps up to about 2 * ``bridge`` px are closed, the mask is thinned (scikit-image) and the longest
    path through the thinned pixels (:func:`longest_pixel_path`) is lightly smoothed (eq. 5, K = 2).
    The order is arbitrary (one end to the other); see :func:`orient`.
    """
    from skimage.morphology import skeletonize

    if np.count_nonzero(mask) < min_pixels:
        return None
    m = mask.astype(np.uint8)
    if bridge > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * bridge + 1, 2 * bridge + 1))
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, kernel)
    x, y, w, h = cv2.boundingRect(m)   # thin only the drawing's box
    pad = 2
    x0, y0 = max(x - pad, 0), max(y - pad, 0)
    box = m[y0:y + h + pad, x0:x + w + pad] > 0
    xy = longest_pixel_path(skeletonize(box))
    if xy is not None:
        xy += (x0, y0)
    if xy is None or len(xy) < 3:
        return None
    return densify(moving_average(xy, 2), 1.0)


def longest_pixel_path(skeleton: np.ndarray) -> np.ndarray | None:
    """The longest shortest path through the 8-connected pixels of a thinned bool image, as pixel
    centres float [n, 2] (x, y); None when it has fewer than two pixels.

    Two Dijkstra passes in the component with the most pixels (the farthest pixel from one of its
    pixels, then the farthest from that one): exact for a tree, which a thinned line is.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, dijkstra

    rr, cc = np.nonzero(skeleton)
    n = len(rr)
    if n < 2:
        return None
    index = np.full(skeleton.shape, -1, np.int64)
    index[rr, cc] = np.arange(n)
    H, W = skeleton.shape
    rows, cols, weights = [], [], []
    for dr, dc in ((0, 1), (1, -1), (1, 0), (1, 1)):   # each neighbour pair once
        r2, c2 = rr + dr, cc + dc
        inside = (r2 >= 0) & (r2 < H) & (c2 >= 0) & (c2 < W)
        j = np.full(n, -1)
        j[inside] = index[r2[inside], c2[inside]]
        hit = j >= 0
        rows.append(np.flatnonzero(hit))
        cols.append(j[hit])
        weights.append(np.full(hit.sum(), np.hypot(dr, dc)))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    _, labels = connected_components(graph, directed=False)
    first = int(np.flatnonzero(labels == np.bincount(labels).argmax())[0])
    dist = dijkstra(graph, directed=False, indices=first)
    a = int(np.nanargmax(np.where(np.isfinite(dist), dist, -1)))
    dist, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
    b = int(np.nanargmax(np.where(np.isfinite(dist), dist, -1)))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    path = np.array(path)
    return np.column_stack((cc[path], rr[path])).astype(float)


def nearest_distances(points: np.ndarray, polyline: np.ndarray, spacing: float = 0.25) -> np.ndarray:
    """Distance [n] from each point [n, 2] to the polyline [m, 2] (densified to ``spacing`` px, so
    the error is below spacing / 2)."""
    from scipy.spatial import cKDTree

    return cKDTree(densify(polyline, spacing)).query(np.asarray(points, float))[0]


def densify(polyline: np.ndarray, spacing: float) -> np.ndarray:
    """The polyline [m, 2] resampled linearly at about ``spacing`` px along its arc length."""
    polyline = np.asarray(polyline, float)
    s = arc_length(polyline)
    if s[-1] <= 0:
        return polyline
    t = np.linspace(0, s[-1], max(2, int(np.ceil(s[-1] / spacing)) + 1))
    return np.column_stack((np.interp(t, s, polyline[:, 0]), np.interp(t, s, polyline[:, 1])))
