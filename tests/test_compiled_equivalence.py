"""The compiled per-frame functions give the same numbers as the NumPy / scikit-fmm computations they
replace (issue 20: faster, the output unchanged).

Bit for bit with the C library's exp, pow and hypot, which the compiled functions call. On a CPU with
AVX-512, NumPy runs its own SIMD kernels of those (its X86_V4 dispatch), which differ from the C
library's by an ulp; there this module is run in a process with those kernels off
(tests/test_compiled_equivalence_cpu.py)."""
import numpy as np
import pytest
import skfmm
from numpy._core._multiarray_umath import __cpu_features__

from sss.curve import resample, resample_numpy
from sss.fields import MAX_EXPONENT, distance_field, extend_outside, extend_outside_numpy, travel_time
from sss.synth import shapes

#: the environment in which NumPy runs no AVX-512 kernels
NUMPY_SIMD_OFF = {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
#: NumPy runs its AVX-512 kernels in this process
NUMPY_AVX512 = bool(__cpu_features__.get("X86_V4"))
pytestmark = pytest.mark.skipif(NUMPY_AVX512, reason=(
    "NumPy's AVX-512 exp, pow and hypot differ from the C library's by an ulp: this module runs in a process "
    "without them (tests/test_compiled_equivalence_cpu.py)"))


def _mask(seed=0):
    rng = np.random.default_rng(seed)
    arms = shapes.SHAPES["star"](0.3)
    image = shapes.render(arms, rng, shape=(480, 640))
    mask = image < 128 if image[240, 320] < 128 else image > 128
    ys, xs = np.nonzero(mask)
    return np.ascontiguousarray(mask[ys.min():ys.max() + 1, xs.min():xs.max() + 1])


@pytest.mark.parametrize("n_points", [1, 2, 7, 1000])
def test_resample_compiled_is_numpy(n_points):
    rng = np.random.default_rng(3)
    cases = [np.zeros((1, 2)), np.zeros((3, 2)), np.array([[0, 0], [1, 0.]]),
             np.array([[0, 0], [1, 0.], [1, 0], [2, 1]]), rng.random((50, 2)),
             np.cumsum(rng.normal(size=(400, 2)), axis=0)]
    for points in cases:
        a, b = resample(points, n_points), resample_numpy(points, n_points)
        assert a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=True)


def test_extend_outside_compiled_is_numpy():
    rng = np.random.default_rng(1)
    for _ in range(300):
        h, w = rng.integers(1, 12, 2)
        mask = rng.random((h, w)) < rng.random()
        T = rng.random((h, w)) * 10
        T[~mask] = np.nan
        for band in (0, 1, 2, 3):
            # OpenCV's border included: an edge pixel no ring reaches takes -DBL_MAX in both
            assert np.array_equal(extend_outside(T, mask, band), extend_outside_numpy(T, mask, band))
    mask = np.ones((3, 3), bool)
    T = np.ones((3, 3))
    T[1, 1] = np.nan  # a body pixel the front never reached: the reference handles it
    assert np.array_equal(extend_outside(T, mask), extend_outside_numpy(T, mask), equal_nan=True)


def test_travel_time_is_skfmm_on_a_masked_array():
    mask = _mask()
    D = distance_field(mask)
    row, col = np.unravel_index(np.argmax(D), D.shape)
    for alpha in (0.0, 0.5, 2.0):
        T = travel_time(mask, D, (col + 0.3, row - 0.2), alpha)
        phi = np.ones(mask.shape)
        sx, sy = col + 0.3, row - 0.2
        r0, r1, c0, c1 = int(sy) - 3, int(sy) + 5, int(sx) - 3, int(sx) + 5
        yy, xx = np.ogrid[r0:r1, c0:c1]
        phi[r0:r1, c0:c1] = np.hypot(xx - sx, yy - sy) - 1.0
        phi[row, col] = min(phi[row, col], -0.25)
        speed = np.exp(np.minimum(alpha * D, MAX_EXPONENT), dtype=np.float64)
        ref = np.ma.filled(skfmm.travel_time(np.ma.MaskedArray(phi, ~mask), speed, order=2), np.nan)
        assert np.array_equal(T, ref, equal_nan=True)
        assert np.array_equal(extend_outside(T, mask), extend_outside_numpy(T, mask))


def _skfmm_reference(mask, D, source, alpha):
    import sss.fields as fields
    saved = fields.USE_COMPILED_FMM
    fields.USE_COMPILED_FMM = False
    try:
        return travel_time(mask, D, source, alpha)
    finally:
        fields.USE_COMPILED_FMM = saved


@pytest.mark.parametrize("case", ["star", "thin", "two_parts", "edge", "blob"])
def test_compiled_march_is_skfmm_bit_for_bit(case):
    rng = np.random.default_rng(7)
    if case == "star":
        mask = _mask(2)
    elif case == "thin":  # one pixel wide, diagonal steps: 4-neighbour fronts stop at some corners
        mask = np.zeros((40, 60), bool)
        for i in range(55):
            mask[int(18 + 12 * np.sin(i / 9)), i] = True
            mask[int(18 + 12 * np.sin(i / 9)) + 1, i] = i % 3 == 0
    elif case == "two_parts":  # a part the front never reaches stays NaN
        mask = np.zeros((30, 50), bool)
        mask[5:25, 3:20] = True
        mask[5:25, 30:45] = True
    elif case == "edge":  # the body touches every side; the source on the edge
        mask = np.ones((25, 35), bool)
        mask[10:14, 10:30] = False
    else:
        mask = rng.random((60, 80)) < 0.75
    D = distance_field(mask)
    ys, xs = np.nonzero(mask)
    for k in range(6):
        j = rng.integers(len(xs)) if k else int(np.argmax(D[ys, xs]))
        source = (xs[j] + rng.uniform(-0.4, 0.4), ys[j] + rng.uniform(-0.4, 0.4))
        if case == "edge" and k == 1:
            source = (0.0, 0.0)
        for alpha in (0.0, 0.5, 3.0):
            try:
                ref = _skfmm_reference(mask, D, source, alpha)
            except (ValueError, RuntimeError) as error:
                with pytest.raises(type(error)):
                    travel_time(mask, D, source, alpha)
                continue
            assert np.array_equal(travel_time(mask, D, source, alpha), ref, equal_nan=True)


def _opencv_distance(mask):
    import cv2

    D = cv2.distanceTransform(mask.view(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.sqrt(np.rint(D * D, out=D), out=D)


def test_distance_field_is_opencvs_exact_transform():
    import cv2

    rng = np.random.default_rng(5)
    masks = [_mask(0), _mask(1), np.ones((1, 1), bool), np.zeros((3, 4), bool), np.ones((5, 7), bool)]
    for k in range(300):
        h, w = (int(v) for v in rng.integers(1, 60, 2))
        if k % 3 == 0:
            mask = rng.random((h, w)) < rng.uniform(0.3, 0.99)
        elif k % 3 == 1:
            mask = np.zeros((h, w), np.uint8)
            cv2.circle(mask, (int(rng.integers(0, w)), int(rng.integers(0, h))), int(rng.integers(1, 40)), 1, -1)
            mask = mask.astype(bool)
        else:
            mask = np.ones((h, w), bool)
            mask[rng.integers(0, h), rng.integers(0, w)] = False
        masks.append(mask)
    for mask in masks:
        a, b = distance_field(mask), _opencv_distance(mask)
        assert a.dtype == b.dtype == np.float32 and a.shape == b.shape
        assert np.array_equal(a, b)


def test_argmax_in_disc_compiled_is_numpy():
    from sss import endpoints as tr

    def numpy_version(field, mask, centre_xy, radius):
        h, w = field.shape
        x0, y0 = max(int(np.floor(centre_xy[0] - radius)), 0), max(int(np.floor(centre_xy[1] - radius)), 0)
        x1, y1 = min(int(np.ceil(centre_xy[0] + radius)) + 1, w), min(int(np.ceil(centre_xy[1] + radius)) + 1, h)
        if x1 <= x0 or y1 <= y0:
            return None
        region = mask[y0:y1, x0:x1] & tr.disc((y1 - y0, x1 - x0), (centre_xy[0] - x0, centre_xy[1] - y0), radius)
        point = tr.argmax_in(field[y0:y1, x0:x1], region)
        return None if point is None else point + (x0, y0)

    rng = np.random.default_rng(2)
    for k in range(2000):
        h, w = rng.integers(1, 30, 2)
        field = rng.normal(size=(h, w)) * 10
        if k % 5 == 0:
            field = np.round(field)  # ties: the first maximum
        if k % 7 == 0:
            field[rng.random((h, w)) < 0.1] = np.nan
        if k % 11 == 0:
            field[rng.random((h, w)) < 0.5] = -np.inf
        mask = rng.random((h, w)) < rng.uniform(0, 1)
        centre = rng.uniform(-8, max(h, w) + 8, 2)
        radius = float(rng.choice([rng.uniform(0.3, 20), 20.0, 0.5]))
        a, b = tr.argmax_in_disc(field, mask, centre, radius), numpy_version(field, mask, centre, radius)
        assert (a is None) == (b is None)
        assert a is None or np.array_equal(a, b, equal_nan=True)


def test_body_mask_flood_fill_is_labelling(monkeypatch):
    import cv2

    from sss.segment import body

    rng = np.random.default_rng(4)
    cases = []
    for k in range(600):
        h, w = (int(v) for v in rng.integers(3, 60, 2))
        blur = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), float(rng.uniform(0.5, 3)))
        fg = (blur > rng.uniform(0.45, 0.6)).astype(np.uint8) * 255
        origin = (int(rng.integers(0, 50)), int(rng.integers(0, 50)))
        frame = (h + origin[1] + int(rng.integers(0, 5)), w + origin[0] + int(rng.integers(0, 5)))
        seed = (origin[0] + rng.uniform(-3, w + 3), origin[1] + rng.uniform(-3, h + 3))
        cases.append((fg, seed, dict(min_area=int(rng.choice([1, 20, 50])), origin=origin, frame_shape=frame)))
    fast = [body.body_mask(fg, seed, **kw) for fg, seed, kw in cases]
    monkeypatch.setattr(body, "_seed_component", lambda *a: None)
    for (fg, seed, kw), a in zip(cases, fast):
        b = body.body_mask(fg, seed, **kw)
        assert (a is None) == (b is None)
        if a is not None:
            assert np.array_equal(a.mask, b.mask) and a.box == b.box and a.area == b.area
            assert (a.largest_hole, a.touches_border, a.self_contact) == (b.largest_hole, b.touches_border, b.self_contact)


def test_keep_connected_flood_fill_is_labelling():
    import cv2

    from sss.segment import levels

    rng = np.random.default_rng(7)
    for k in range(600):
        h, w = (int(v) for v in rng.integers(1, 60, 2))
        blur = cv2.GaussianBlur(rng.random((h, w)).astype(np.float32), (0, 0), float(rng.uniform(0.3, 3)))
        candidates = blur > rng.uniform(0.4, 0.6) if k % 2 else rng.random((h, w)) < rng.uniform(0.2, 0.8)
        seeds = rng.random((h, w)) < rng.choice([0.0, 0.001, 0.01, 0.1, 0.5])
        a, b = levels.keep_connected(candidates, seeds), levels._keep_connected_labelled(candidates, seeds)
        assert a.dtype == b.dtype == np.uint8 and np.array_equal(a, b)


def test_local_background_in_one_pass_is_two():
    import cv2

    from sss.segment.levels import local_background

    rng = np.random.default_rng(1)
    for _ in range(40):
        h, w = (int(v) for v in rng.integers(32, 300, 2))
        image = (rng.random((h, w)) * 255).astype(np.float32)
        exclude = rng.random((h, w)) < 0.1
        keep = (~exclude).astype(np.float32)
        small = (max(w // 4, 1), max(h // 4, 1))
        weight = cv2.GaussianBlur(cv2.resize(keep, small, interpolation=cv2.INTER_AREA), (0, 0), 4.0)
        values = cv2.GaussianBlur(cv2.resize(image * keep, small, interpolation=cv2.INTER_AREA), (0, 0), 4.0)
        expected = cv2.resize(np.where(weight > 1e-3, values / np.maximum(weight, 1e-3), 7.0).astype(np.float32),
                              (w, h), interpolation=cv2.INTER_LINEAR)
        assert np.array_equal(local_background(image, exclude, 7.0), expected)
