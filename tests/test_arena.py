"""The arena (sss.arena): dishes, well plates, tanks and plain frames found with known answers."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from sss.errors import InputError
from sss.segment.arena import (
    Arena,
    arena_from_include,
    draw_arena,
    find_arena,
    find_arena_in,
)
from sss.synth import several as sv

REAL = Path(__file__).resolve().parents[1] / ".." / "shared" / "realdata"
REAL = REAL if REAL.is_dir() else Path("/work/shared/realdata")
DISH = REAL / "zebrafish_dish" / "000.png"
LARVA = REAL / "zebrafish_larva" / "000.png"

FLOOR, WALL, OUTSIDE, ANIMAL = 200, 70, 35, 60


def finish(img, rng, noise=3.0, blur=1.5):
    """Blurred (optics) and noisy (sensor) uint8 version of a drawn float image."""
    img = cv2.GaussianBlur(img.astype(np.float32), (0, 0), blur)
    img = img + rng.normal(0, noise, img.shape)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)


def larva(img, x, y, angle, length=40, width=7):
    """A dark tapered 'larva': a filled ellipse with a darker head."""
    cv2.ellipse(img, ((x, y), (length, width), angle), ANIMAL, -1)
    dx, dy = np.cos(np.deg2rad(angle)) * length * 0.35, np.sin(np.deg2rad(angle)) * length * 0.35
    cv2.circle(img, (round(x + dx), round(y + dy)), int(width * 0.8), 30, -1)


def plate(shape, centres, r, rng, square=False, noise=3.0, larvae=()):
    """A plate of bright wells (discs, or rounded squares of side 2r) with a dark wall ring each, on
    a dark plate; a larva in the wells whose index is in ``larvae``."""
    img = np.full(shape, OUTSIDE, np.float32)
    for k, (cx, cy) in enumerate(centres):
        if square:
            wall = r + 6
            cv2.rectangle(img, (int(cx - wall), int(cy - wall)), (int(cx + wall), int(cy + wall)), WALL, -1)
            corner = r // 4
            inner = np.zeros(shape, np.uint8)
            x0, y0, x1, y1 = int(cx - r), int(cy - r), int(cx + r), int(cy + r)
            cv2.rectangle(inner, (x0 + corner, y0), (x1 - corner, y1), 1, -1)
            cv2.rectangle(inner, (x0, y0 + corner), (x1, y1 - corner), 1, -1)
            for px, py in ((x0 + corner, y0 + corner), (x1 - corner, y0 + corner),
                           (x0 + corner, y1 - corner), (x1 - corner, y1 - corner)):
                cv2.circle(inner, (px, py), corner, 1, -1)
            img[inner > 0] = FLOOR
        else:
            cv2.circle(img, (int(cx), int(cy)), int(r + 6), WALL, -1)
            cv2.circle(img, (int(cx), int(cy)), int(r), FLOOR, -1)
        if k in larvae:
            larva(img, cx + 0.3 * r, cy - 0.2 * r, 30.0 * k, length=0.6 * r, width=0.12 * r)
    return finish(img, rng, noise)


def assert_inside(arena, points):
    mask = arena.mask()
    for x, y in points:
        assert mask[round(y), round(x)], f"({x}, {y}) should lie inside the arena"


def assert_outside(arena, points):
    mask = arena.mask()
    for x, y in points:
        assert not mask[round(y), round(x)], f"({x}, {y}) should lie outside the arena"


def match_wells(arena, centres, r, tol=2.0):
    """Each true well has exactly one region, its circle within ``tol`` px (centre and radius)."""
    assert arena.kind == "wells"
    assert len(arena.regions) == len(centres)
    found = np.array([reg.circle[:2] for reg in arena.regions])
    for cx, cy in centres:
        d = np.hypot(found[:, 0] - cx, found[:, 1] - cy)
        k = int(np.argmin(d))
        assert d[k] <= tol, f"well at ({cx}, {cy}): nearest region centre {found[k]} is {d[k]:.2f} px off"
        assert abs(arena.regions[k].circle[2] - r) <= tol, (arena.regions[k].circle, r)


# -- the real dish ----------------------------------------------------------------------------------

# The floor's edge read by eye on zoomed crops of zebrafish_dish/000.png, at 16 places round the rim
# (the floor continues past the bottom border). The floor is not quite a circle: a shadow of the wall
# dents it by up to ~20 px at the lower right, and it bulges ~15 px at the upper right. The
# least-squares circle through these points is (503.4, 527.5) r 502.4.
DISH_RIM_BY_EYE = [(7, 512), (1006, 512), (500, 29), (151, 171), (860, 170), (150, 893), (846, 868),
                   (993, 359), (718, 76), (333, 66), (21, 359), (26, 704), (254, 960), (678, 1002),
                   (862, 874), (980, 704)]
DISH_CIRCLE_BY_EYE = (503.4, 527.5, 502.4)
# Three larvae by eye: head (between the eyes) and tail tip of each.
DISH_LARVAE = [[(503, 395), (545, 478)], [(809, 562), (816, 660)], [(255, 790), (330, 741)]]


@pytest.fixture(scope="module")
def dish():
    if not DISH.exists():
        pytest.skip(f"{DISH} is not here")
    return cv2.imread(str(DISH), cv2.IMREAD_GRAYSCALE)


def test_by_eye_circle_is_the_least_squares_circle_of_the_rim_points():
    p = np.array(DISH_RIM_BY_EYE, float)
    A = np.column_stack([2 * p, np.ones(len(p))])
    s = np.linalg.lstsq(A, (p ** 2).sum(1), rcond=None)[0]
    r = np.sqrt(s[2] + s[0] ** 2 + s[1] ** 2)
    assert np.allclose((s[0], s[1], r), DISH_CIRCLE_BY_EYE, atol=0.1)


def test_real_dish_disc_larvae_inside_corners_outside(dish):
    arena = find_arena(dish)
    assert arena.kind == "dish" and len(arena.regions) == 1
    cx, cy, r = arena.regions[0].circle
    ex, ey, er = DISH_CIRCLE_BY_EYE
    assert np.hypot(cx - ex, cy - ey) <= 3.0, (cx, cy)
    assert abs(r - er) <= 3.0, r
    assert_inside(arena, [p for lar in DISH_LARVAE for p in lar])
    assert_outside(arena, [(5, 5), (1018, 5), (5, 1018), (1018, 1018), (60, 60), (960, 60)])
    # the floor goes on past the bottom border: the region reaches it
    assert arena.mask()[1023, 430:570].all()


def test_real_dish_region_stays_off_the_dark_rim(dish):
    arena = find_arena(dish)
    mask = arena.mask()
    # a few px beyond every rim point read by eye (radially, where the floor has given way to the
    # wall) is outside ...
    ex, ey, _ = DISH_CIRCLE_BY_EYE
    beyond = [(x + 6 * (x - ex) / np.hypot(x - ex, y - ey), y + 6 * (y - ey) / np.hypot(x - ex, y - ey))
              for x, y in DISH_RIM_BY_EYE]
    assert_outside(arena, beyond)
    # ... and the region's own edge is on bright floor, not on the wall: the floor's typical grey is
    # ~165, the wall's < 60 and the threshold between them ~119
    ring = mask & ~cv2.erode(mask.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    ring[-1, :] = False  # the image border is no rim
    smooth = cv2.GaussianBlur(dish, (0, 0), 2.0)
    assert np.percentile(smooth[ring], 2) > 119
    # nearly all of the floor is kept (the region is the floor, not a small safe disc inside it)
    floor = cv2.GaussianBlur(dish, (0, 0), 3.0) > 119
    assert np.count_nonzero(mask & floor) > 0.97 * np.count_nonzero(floor)


def test_real_dish_median_of_frames_gives_the_same_dish(dish):
    frames = [cv2.imread(str(DISH.parent / f"{i:03d}.png"), cv2.IMREAD_GRAYSCALE) for i in range(0, 98, 12)]
    frames = [f for f in frames if f is not None]
    arena = find_arena_in(frames)
    assert arena.kind == "dish"
    assert np.allclose(arena.regions[0].circle, find_arena(dish).regions[0].circle, atol=2.0)


def test_real_larva_crop_is_the_whole_frame_or_holds_the_larva():
    if not LARVA.exists():
        pytest.skip(f"{LARVA} is not here")
    gray = cv2.imread(str(LARVA), cv2.IMREAD_GRAYSCALE)
    arena = find_arena(gray)
    assert arena.kind == "frame"  # a window inside the dish: no rim in view
    assert arena.mask().all()
    assert_inside(arena, [(134, 106), (136, 116), (190, 100), (233, 93)])


def test_draw_arena_outlines_the_dish(dish, tmp_path):
    arena = find_arena(dish)
    drawn = draw_arena(dish, arena)
    assert drawn.shape == dish.shape + (3,) and drawn.dtype == np.uint8
    # the outside is darkened, the inside untouched away from the outline
    assert drawn[5, 5].max() < dish[5, 5] or dish[5, 5] < 2
    assert (drawn[512, 300] == dish[512, 300]).all()
    assert cv2.imwrite(str(tmp_path / "arena.png"), drawn)


# -- synthetic plates, tanks, dishes ----------------------------------------------------------------

SIX = [(192 + 320 * c, 190 + 320 * r) for r in range(2) for c in range(3)]
TWENTY_FOUR = [(137 + 150 * c, 135 + 150 * r) for r in range(4) for c in range(6)]


def test_six_well_plate(rng):
    img = plate((700, 1024), SIX, 140, rng, larvae=(0, 2, 5))
    arena = find_arena(img)
    match_wells(arena, SIX, 140)
    assert arena.grid == (2, 3)
    assert all(reg.shape == "disc" for reg in arena.regions)
    # numbered row by row, left to right
    assert [arena.region_of(x, y) for x, y in SIX] == list(range(6))
    # the larvae are inside their wells; the plastic between wells is outside
    assert_inside(arena, [(x + 0.3 * 140, y - 0.2 * 140) for k, (x, y) in enumerate(SIX) if k in (0, 2, 5)])
    assert_outside(arena, [(352, 190), (192, 350), (5, 5)])
    masks = arena.region_masks()
    assert len(masks) == 6 and not np.any(np.sum(masks, axis=0) > 1)
    for m, bbox in zip(masks, arena.bboxes):
        ys, xs = np.nonzero(m)
        assert bbox == (xs.min(), ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1)


@pytest.mark.parametrize("noise", [3.0, 10.0])
def test_twenty_four_well_plate(rng, noise):
    img = plate((720, 1024), TWENTY_FOUR, 62, rng, noise=noise, larvae=(1, 7, 12, 22))
    arena = find_arena(img)
    match_wells(arena, TWENTY_FOUR, 62)
    assert arena.grid == (4, 6)
    # a well's region excludes its wall ring (62 .. 68 px from the centre) and keeps its floor
    x, y = TWENTY_FOUR[7]
    mask = arena.region_masks()[arena.region_of(x, y)]
    assert mask[int(y), int(x + 55)] and not mask[int(y), int(x + 62)]
    assert_inside(arena, [(x + 0.3 * 62, y - 0.2 * 62)])


def test_rounded_square_wells(rng):
    centres = [(160 + 230 * c, 150 + 230 * r) for r in range(3) for c in range(4)]
    img = plate((730, 1000), centres, 90, rng, square=True, larvae=(3, 6))
    arena = find_arena(img)
    assert arena.kind == "wells" and len(arena.regions) == 12 and arena.grid == (3, 4)
    for reg, (cx, cy) in zip(arena.regions, centres):
        assert reg.shape == "rect"
        (rx, ry), (w, h), _ = reg.rect
        # the side within 3 px: the threshold between the floor and the darker class (wall ring and
        # plate together) sits below the floor-wall midpoint, so the blurred edge is found ~1 px out
        assert np.hypot(rx - cx, ry - cy) <= 2.0 and abs(w - 181) <= 3.0 and abs(h - 181) <= 3.0


def test_tank_lit_rectangle(rng):
    img = np.full((768, 1024), OUTSIDE, np.float32)
    img[120:620, 150:850] = FLOOR  # pixels x 150..849, y 120..619
    larva(img, 400, 300, 20, length=60, width=10)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "tank" and len(arena.regions) == 1
    reg = arena.regions[0]
    (cx, cy), (w, h), angle = reg.rect
    if abs(angle) % 180 > 45:  # cv2 may report the rectangle turned by 90 degrees
        w, h = h, w
    assert np.hypot(cx - 499.5, cy - 369.5) <= 2.0 and abs(w - 700) <= 2.0 and abs(h - 500) <= 2.0
    x, y, bw, bh = reg.bbox  # shrunk inside by the margin
    assert 150 <= x <= 158 and 120 <= y <= 128 and 684 <= bw <= 700 and 484 <= bh <= 500
    assert_inside(arena, [(400, 300), (420, 307)])


def test_plain_bright_frame_with_a_worm_is_the_frame(rng):
    img = np.full((512, 640), 190, np.float32)
    t = np.linspace(0, 1, 60)
    worm = np.column_stack([100 + 300 * t, 250 + 60 * np.sin(6 * t)]).astype(np.int32)
    cv2.polylines(img, [worm], False, 50, 12)
    arena = find_arena(finish(img, rng, noise=10.0))
    assert arena.kind == "frame" and len(arena.regions) == 1
    assert arena.mask().all() and arena.bboxes == [(0, 0, 640, 512)]


def test_worm_touching_the_border_of_a_plain_frame_is_still_the_frame(rng):
    img = np.full((400, 400), 180, np.float32)
    cv2.line(img, (0, 200), (120, 220), 40, 14)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "frame" and arena.mask().all()


def test_a_floor_cut_straight_across_by_a_dark_line_is_found_without_a_circle_through_its_edge(rng):
    # each part's edge inside the frame is one straight line: no circle fits it (its least-squares
    # system is singular), and the arena is what the rectangles say (the run used to stop here)
    img = np.full((200, 300), 200, np.float32)
    cv2.line(img, (0, 60), (299, 60), 40, 3)
    arena = find_arena(finish(img, rng, noise=3.0))
    assert arena.mask()[[30, 150], [150, 150]].all()  # both sides of the line are floor
    assert not arena.mask()[60, 150]  # the line is not


def test_disc_cut_by_the_image_border(rng):
    img = np.full((800, 800), OUTSIDE, np.float32)
    cv2.circle(img, (400, 450), 426, WALL, -1)
    cv2.circle(img, (400, 450), 420, FLOOR, -1)  # cut by the left, right and bottom borders
    larva(img, 300, 500, 45, length=60, width=9)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "dish"
    cx, cy, r = arena.regions[0].circle
    assert np.hypot(cx - 400, cy - 450) <= 2.0 and abs(r - 420) <= 2.0
    mask = arena.mask()
    assert mask[799, 400] and mask[450, 0] and mask[450, 799]  # the floor goes on past the border
    assert not mask[30, 400] and not mask[5, 5]  # the rim at the top and the corners are out
    assert_inside(arena, [(300, 500)])


@pytest.mark.parametrize("noise", [3.0, 10.0])
def test_dish_with_larvae_one_against_the_rim(rng, noise):
    img = np.full((1024, 1024), OUTSIDE, np.float32)
    cv2.circle(img, (520, 500), 470, WALL, -1)
    cv2.circle(img, (520, 500), 450, FLOOR, -1)
    for x, y, a in ((400, 400, 10), (700, 650, 100), (300, 700, 60)):
        larva(img, x, y, a, length=70, width=10)
    larva(img, 520 + 445, 500, 0, length=70, width=10)  # lying across the rim at the right
    arena = find_arena(finish(img, rng, noise=noise))
    assert arena.kind == "dish"
    cx, cy, r = arena.regions[0].circle
    assert np.hypot(cx - 520, cy - 500) <= 2.0 and abs(r - 450) <= 2.0
    assert_inside(arena, [(400, 400), (700, 650), (300, 700), (940, 500)])  # the last: larva on the rim
    assert_outside(arena, [(520 + 455, 300), (520, 500 - 455), (10, 10)])


def test_dish_lit_from_one_side_keeps_its_dim_side(rng):
    # a lamp above the frame: the dish falls from 200 at its top to 80 at its bottom, below the grey
    # level of a lit patch of the box's wall above it (150), so Otsu's one level cut the dim side off
    # (the circle 9 px short, a larva there outside); the floor's edge is the wall's steep step
    H, W = 768, 1024
    img = np.full((H, W), OUTSIDE, np.float32)
    img[0:50, 640:1000] = 150
    yy, xx = np.mgrid[:H, :W]
    cx, cy, r = 500, 420, 330
    disc = (xx - cx) ** 2 + (yy - cy) ** 2 <= r ** 2
    img[disc] = (200 - 120 * (yy - (cy - r)) / (2 * r))[disc]
    larva(img, 500, 700, 10, length=60, width=9)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "dish"
    fx, fy, fr = arena.regions[0].circle
    assert np.hypot(fx - cx, fy - cy) <= 2.0 and abs(fr - r) <= 2.0
    assert_inside(arena, [(500, 700), (500, 740), (480, 120)])
    assert_outside(arena, [(800, 25), (500, 770 - 10), (100, 400)])


def test_lit_patches_of_the_box_that_touch_a_dish_are_outside_it(rng):
    # the planarians' set-up: a lamp lights two patches of the box's wall as bright as the dish, and
    # they touch its rim (top right, left), so the bright floor is the dish and the patches in one
    # part; a dish is round, and what of that part bulges beyond its wall's circle is no floor
    H, W = 768, 1024
    img = np.full((H, W), OUTSIDE, np.float32)
    cx, cy, r = 500, 400, 340
    cv2.rectangle(img, (620, 0), (980, 120), FLOOR - 20, -1)  # along the box's top edge
    cv2.ellipse(img, ((185, 380), (120, 200), 0), FLOOR - 30, -1)  # on its left wall
    cv2.circle(img, (cx, cy), r, FLOOR, -1)
    larva(img, 500, 690, 10, length=60, width=9)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "dish"
    fx, fy, fr = arena.regions[0].circle
    assert np.hypot(fx - cx, fy - cy) <= 2.0 and abs(fr - r) <= 2.0
    assert_inside(arena, [(500, 690), (cx, cy - r + 10), (cx - r + 10, cy)])
    assert_outside(arena, [(900, 40), (760, 30), (140, 380), (150, 330)])


@pytest.mark.parametrize("count, length, grid", [(6, 60.0, (2, 3)), (14, 40.0, (3, 5))])
def test_wells_lit_from_one_side_stay_the_wells(count, length, grid):
    # the lamp lights the plastic above the plate to a patch as bright as the far wells: grown over
    # its light's fade it would be the largest bright part (6 wells), and about a well's size it
    # broke the grid (14 small wells: one "dish" was found); either way the plate was no grid
    frames, _ = sv.scene("wells", count, length, 9, lamp=0.6)
    arena = find_arena_in(frames)
    assert arena.kind == "wells" and len(arena.regions) == count and arena.grid == grid


def test_find_arena_in_ignores_moving_animals(rng):
    frames = []
    for k in range(7):
        img = np.full((600, 600), OUTSIDE, np.float32)
        cv2.circle(img, (300, 300), 260, FLOOR, -1)
        larva(img, 150 + 40 * k, 300, 0, length=50, width=8)
        frames.append(finish(img, rng))
    arena = find_arena_in(frames)
    assert arena.kind == "dish"
    assert np.allclose(arena.regions[0].circle, (300, 300, 260), atol=2.0)


def test_colour_and_other_dtypes(rng):
    img = plate((700, 1024), SIX, 140, rng)
    bgr = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    as16 = img.astype(np.uint16) * 256
    for frame in (bgr, as16, img.astype(np.float32) / 255):
        arena = find_arena(frame)
        match_wells(arena, SIX, 140)


def test_arena_from_include_rectangles_and_polygons():
    arena = arena_from_include((100, 200), [[10, 20, 30, 40], [[100, 10], [150, 10], [150, 60], [100, 60]]])
    assert isinstance(arena, Arena) and arena.kind == "include" and len(arena.regions) == 2
    a, b = arena.region_masks()
    assert a.sum() == 30 * 40 and a[20, 10] and a[59, 39] and not a[60, 39] and not a[20, 40]
    assert b.sum() == 51 * 51 and b[10, 100] and b[60, 150]
    assert arena.bboxes == [(10, 20, 30, 40), (100, 10, 51, 51)]
    assert (arena.mask() == (a | b)).all()
    assert arena.region_of(15, 25) == 0 and arena.region_of(120, 30) == 1 and arena.region_of(5, 5) == -1
    labels = arena.labels()
    assert labels[25, 15] == 1 and labels[30, 120] == 2 and labels[5, 5] == 0


def test_arena_from_include_single_rectangle_and_clipping():
    arena = arena_from_include((50, 60), [40, 30, 100, 100])
    assert len(arena.regions) == 1 and arena.bboxes == [(40, 30, 20, 20)]


@pytest.mark.parametrize("bad", [[], None, [[1, 2, 3]], [[[0, 0], [5, 5]]], [[0, 0, -5, 5]],
                                 [[500, 500, 10, 10]], [["a", "b", "c", "d"]], [[0, 0, np.nan, 4]]])
def test_arena_from_include_bad_regions(bad):
    with pytest.raises(InputError):
        arena_from_include((100, 100), bad)


@pytest.mark.parametrize("bad", [np.zeros((0, 0), np.uint8), np.zeros(10, np.uint8),
                                 np.zeros((5, 5, 7), np.uint8), np.full((40, 40), np.nan), "frame.png"])
def test_find_arena_bad_frames(bad):
    with pytest.raises(InputError):
        find_arena(bad)


def test_find_arena_in_bad_frames():
    with pytest.raises(InputError):
        find_arena_in([])
    with pytest.raises(InputError):
        find_arena_in([np.zeros((50, 50), np.uint8), np.zeros((60, 50), np.uint8)])


def test_uniform_and_tiny_frames_are_the_frame():
    for img in (np.full((300, 300), 128, np.uint8), np.zeros((8, 8), np.uint8)):
        arena = find_arena(img)
        assert arena.kind == "frame" and arena.mask().all()


def test_dish_larger_than_the_view_leaves_dark_corners_outside(rng):
    img = np.full((1024, 1024), OUTSIDE, np.float32)
    cv2.circle(img, (512, 512), 680, FLOOR, -1)  # only the corners are outside (~2 % of the frame)
    larva(img, 500, 500, 30, length=70, width=10)
    arena = find_arena(finish(img, rng))
    assert arena.kind == "dish"
    cx, cy, r = arena.regions[0].circle
    assert np.hypot(cx - 512, cy - 512) <= 2.0 and abs(r - 680) <= 2.0
    assert_outside(arena, [(3, 3), (1020, 3), (3, 1020), (1020, 1020)])
    assert_inside(arena, [(500, 500), (512, 0), (0, 512), (1023, 512), (512, 1023)])


def test_strong_vignetting_is_no_dish(rng):
    yy, xx = np.mgrid[:600, :600]
    img = 200 * (1 - 0.8 * ((xx - 300) ** 2 + (yy - 300) ** 2) / (2 * 300 ** 2))
    arena = find_arena(finish(img, rng, noise=5.0))
    assert arena.kind == "frame" and arena.mask().all()


def test_ninety_six_well_plate(rng):
    centres = [(80 + 90 * c, 70 + 90 * r) for r in range(8) for c in range(12)]
    img = plate((800, 1140), centres, 38, rng, noise=10.0, larvae=(0, 50, 95))
    arena = find_arena(img)
    match_wells(arena, centres, 38)
    assert arena.grid == (8, 12)
