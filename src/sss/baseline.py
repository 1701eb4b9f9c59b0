"""The natural alternative to the skeletonizer: scikit-image's ``skeletonize`` plus skan's longest path.

This is what one would write without the paper's method: thin the body mask to a one-pixel skeleton
(:func:`skimage.morphology.skeletonize`), turn it into a graph of branches with skan
(:class:`skan.Skeleton`: junctions and end points are the nodes, the pixel paths between them the
edges), and take the longest of the shortest paths between two nodes (the graph's diameter; for the
tree that a hole-free body gives, simply its longest end-to-end path). It is used by
``benchmarks/bench_baseline.py`` to compare accuracy, length coverage and speed on the same frames.

What it does not give: sub-pixel positions (the points are pixel centres), the part of the body
beyond the skeleton's end points (a thinned tube stops about one local half-width short of each
end), a basal-to-tip direction beyond "the thicker end first", and, for several arms, any arm
identity from frame to frame.

Coordinates follow ``docs/formats.md``: (x, y) px, pixel ``img[r, c]`` centred at ``(c, r)``.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import shortest_path

from .curve import moving_average, resample
from .segment import body_mask, foreground


def _graph(mask: np.ndarray):
    """skan Skeleton of ``mask`` and its node graph, or None when the skeleton has no branch.

    Returns (skeleton, nodes [k] pixel ids, dist [k, k] path length between nodes, pred [k, k],
    edge {(i, j): branch index} with the shortest branch per node pair).
    """
    from skan import Skeleton
    from skimage.morphology import skeletonize

    skel = skeletonize(np.asarray(mask, bool))
    if np.count_nonzero(skel) < 2:
        return None
    S = Skeleton(skel)
    if S.n_paths == 0:
        return None
    paths = S.paths_list()
    S._sss_paths = paths  # paths_list() rebuilds the lists on every call
    lengths = S.path_lengths()
    ends = np.array([(p[0], p[-1]) for p in paths])
    nodes, index = np.unique(ends, return_inverse=True)
    index = index.reshape(-1, 2)
    edge = {}
    for b, (i, j) in enumerate(index):
        if i == j:  # a loop branch never lies on a shortest path
            continue
        key = (min(i, j), max(i, j))
        if key not in edge or lengths[b] < lengths[edge[key]]:
            edge[key] = b
    if not edge:
        return None
    rows = [k[0] for k in edge] + [k[1] for k in edge]
    cols = [k[1] for k in edge] + [k[0] for k in edge]
    weights = [lengths[b] for b in edge.values()] * 2
    adjacency = coo_matrix((weights, (rows, cols)), shape=(len(nodes), len(nodes))).tocsr()
    dist, pred = shortest_path(adjacency, directed=False, return_predecessors=True)
    return S, nodes, dist, pred, edge


def _chain(S, nodes, pred, edge, a: int, b: int) -> np.ndarray:
    """Pixel coordinates (x, y) [n, 2] of the shortest node path from node ``a`` to node ``b``."""
    order = [b]
    while order[-1] != a:
        order.append(pred[a, order[-1]])
    order = order[::-1]
    pieces = []
    for i, j in zip(order[:-1], order[1:]):
        branch = edge[(min(i, j), max(i, j))]
        rc = S.path_coordinates(branch)
        if S._sss_paths[branch][0] != nodes[i]:
            rc = rc[::-1]
        pieces.append(rc if not pieces else rc[1:])
    rc = np.concatenate(pieces).astype(float)
    return rc[:, ::-1].copy()


def _depth(mask):
    import cv2

    return cv2.distanceTransform(np.asarray(mask, np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)


def _depth_at(D, xy):
    r = np.clip(np.round(xy[:, 1]).astype(int), 0, D.shape[0] - 1)
    c = np.clip(np.round(xy[:, 0]).astype(int), 0, D.shape[1] - 1)
    return D[r, c]


def skimage_centreline(mask: np.ndarray) -> np.ndarray | None:
    """The longest skeleton path of a body mask: float [n, 2] (x, y) px, or None.

    The path runs through skeleton pixel centres from one end point to the other, ordered from the
    thicker end (the larger mean distance to the boundary over the first fifth of the path; the
    same rule as the skeletonizer's automatic start). None when the mask is empty or its skeleton
    has fewer than two pixels.
    """
    mask = np.asarray(mask, bool)
    if not mask.any():
        return None
    graph = _graph(mask)
    if graph is None:
        return None
    S, nodes, dist, pred, edge = graph
    finite = np.where(np.isfinite(dist), dist, -1.0)
    a, b = np.unravel_index(np.argmax(finite), finite.shape)
    xy = _chain(S, nodes, pred, edge, a, b)
    D = _depth(mask)
    fifth = max(1, len(xy) // 5)
    depth = _depth_at(D, xy)
    if depth[:fifth].mean() < depth[-fifth:].mean():
        xy = xy[::-1].copy()
    return xy


def skimage_arms(mask: np.ndarray, arms: int) -> list[np.ndarray] | None:
    """Several arms from one skeleton: the paths from the graph node nearest the deepest body
    point (a star's disc centre) to the ``arms`` end points farthest from it along the skeleton.

    Returns a list of float [n, 2] (x, y) px, centre to tip, in no particular order (no arm
    identity), or None when the skeleton has fewer than ``arms`` end points.
    """
    mask = np.asarray(mask, bool)
    if not mask.any():
        return None
    if arms == 1:
        c = skimage_centreline(mask)
        return None if c is None else [c]
    graph = _graph(mask)
    if graph is None:
        return None
    S, nodes, dist, pred, edge = graph
    D = _depth(mask)
    r, c = np.unravel_index(np.argmax(D), D.shape)
    coords = S.coordinates[nodes]  # (row, col) per node
    centre = int(np.argmin(np.hypot(coords[:, 0] - r, coords[:, 1] - c)))
    degree = S.degrees[nodes]
    reach = np.where((degree == 1) & np.isfinite(dist[centre]), dist[centre], -1.0)
    order = np.argsort(reach)[::-1][:arms]
    if len(order) < arms or reach[order[-1]] <= 0:
        return None
    return [_chain(S, nodes, pred, edge, centre, int(end)) for end in order]


def smoothed(curve: np.ndarray, K: int = 4, n_points: int = 1000) -> np.ndarray:
    """The skeletonizer's own curve step (eq. 5 moving average, cubic resampling) on a pixel path."""
    return resample(moving_average(curve, K), n_points)


def skimage_frame(gray, arms: int = 1, threshold="otsu", polarity="dark", min_area: int = 50):
    """The baseline on one uint8 frame: the same segmentation as ``sss skeletonize`` (largest
    component, holes filled; the baseline has no basal point to seed it), then
    :func:`skimage_arms`. Returns a list of float [n, 2] (x, y) frame px per arm, or None."""
    fg, _ = foreground(gray, threshold, polarity, None)
    seg = body_mask(fg, None, min_area=min_area)
    if seg is None:
        return None
    curves = skimage_arms(seg.mask, arms)
    offset = np.array(seg.box[:2], float)
    return None if curves is None else [c + offset for c in curves]


def skimage_skeletonize_video(source, arms: int = 1, threshold="otsu", polarity="auto",
                              min_area: int = 50, roi=None, frames=None, channel="gray"):
    """Stream a video through :func:`skimage_frame`; yields ``(index, curves)`` (curves as there).

    With ``polarity="auto"`` the polarity is decided once, on the first frame, as the skeletonizer does.
    """
    from .io.video import open_frames

    used = polarity
    for index, gray in open_frames(source, roi, frames, channel):
        if used == "auto":
            used = foreground(gray, threshold, "auto", None)[1]
        yield index, skimage_frame(gray, arms, threshold, used, min_area)
