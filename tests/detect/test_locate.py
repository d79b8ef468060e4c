"""Board regions from saddle points: the crop holds every corner, clutter and empty images."""

import cv2
import numpy as np

from camchar.calib import PinholeBrown
from camchar.detect.chessboard import detect_chessboard
from camchar.detect.locate import Region, board_regions, chessboard_regions, saddle_points
from camchar.synth.poses import sample_poses
from camchar.synth.render import Renderer, RenderSettings
from camchar.targets import Board

BOARD = Board("chessboard", 9, 6, 0.026)


def _views(n=6, seed=2):
    cam = PinholeBrown((640, 480), fx=520.0, fy=520.0, cx=319.5, cy=239.5, k1=-0.15)
    r = Renderer(cam, 2)
    rng = np.random.default_rng(seed)
    out = []
    for p in sample_poses(cam, BOARD, n, seed=seed, fill=(0.2, 0.45)):
        out.append(r.render(BOARD, p, RenderSettings(noise_dn=1.0), rng))
    return out


def test_region_holds_every_corner_and_is_small():
    for img in _views():
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
        assert det.status == "found"
        boxes = chessboard_regions(img, BOARD.n_points)
        assert boxes, "no region found for a clearly visible board"
        x0, y0, x1, y1 = boxes[0]
        px = det.pixels
        assert np.all((px[:, 0] > x0) & (px[:, 0] < x1) & (px[:, 1] > y0) & (px[:, 1] < y1))
        assert (x1 - x0) * (y1 - y0) < 0.7 * img.size
        assert "board region" in det.meta["detector"]


def test_saddle_points_sit_on_the_corners():
    img = _views(2)[0]
    det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
    pts, strength = saddle_points(img, 3 * BOARD.n_points)
    d = np.linalg.norm(det.pixels[:, None] - pts[None], axis=2).min(axis=1)
    assert np.median(d) < 1.5  # half-resolution peaks: within a pixel or so of each corner
    assert np.all(np.diff(strength) <= 0)


def test_no_board_no_region_and_clutter_is_second():
    rng = np.random.default_rng(0)
    noise = cv2.GaussianBlur(rng.integers(0, 256, (480, 640), dtype=np.uint8), (0, 0), 1.5)
    assert chessboard_regions(noise, BOARD.n_points) == []
    assert chessboard_regions(np.full((480, 640), 128, np.uint8), BOARD.n_points) == []
    # a board and, elsewhere, a 3x3 patch of squares (too few corners to be the board)
    img = np.full((480, 640), 200, np.uint8)
    for r in range(7):
        for c in range(10):
            if (r + c) % 2 == 0:
                img[60 + 20 * r:80 + 20 * r, 300 + 20 * c:320 + 20 * c] = 40
    for r in range(3):
        for c in range(3):
            if (r + c) % 2 == 0:
                img[350 + 15 * r:365 + 15 * r, 40 + 15 * c:55 + 15 * c] = 40
    boxes = chessboard_regions(cv2.GaussianBlur(img, (0, 0), 1.0), BOARD.n_points)
    assert len(boxes) == 1
    x0, y0, x1, y1 = boxes[0]
    assert x0 <= 320 and x1 >= 480 and y0 <= 80 and y1 >= 180 and x0 > 100


def test_irregular_classic_grid_is_refused():
    # the classic detector's border corners half a square off (steep views) must not pass
    from camchar.detect.chessboard import grid_is_regular

    rng = np.random.default_rng(1)
    for img in _views(4, seed=5):
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
        assert grid_is_regular(det.pixels, BOARD.cols, BOARD.rows)
        bad = det.pixels.copy()
        i = int(rng.integers(0, BOARD.rows)) * BOARD.cols + BOARD.cols - 1   # a row's last corner
        step = bad[i] - bad[i - 1]
        bad[i] -= 0.45 * step
        assert not grid_is_regular(bad, BOARD.cols, BOARD.rows)


def _decoys(img, px, n):
    """``n`` small boxes in the image's corners and edges, away from the board's corners."""
    H, W = img.shape
    cands = [(0, 0, 48, 48), (W - 48, 0, W, 48), (0, H - 48, 48, H), (W - 48, H - 48, W, H),
             (W // 2 - 24, 0, W // 2 + 24, 48), (W // 2 - 24, H - 48, W // 2 + 24, H)]
    out = [b for b in cands if not np.any((px[:, 0] > b[0] - 10) & (px[:, 0] < b[2] + 10)
                                          & (px[:, 1] > b[1] - 10) & (px[:, 1] < b[3] + 10))]
    assert len(out) >= n
    return out[:n]


def test_more_regions_than_searched_keep_the_full_frame_open(monkeypatch):
    # clutter groups that outnumber the searched regions must not hide the board
    import camchar.detect.chessboard as cb

    img = _views(1, seed=7)[0]
    px = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m).pixels
    for n, found in ((cb.MAX_REGIONS, False), (cb.MAX_REGIONS + 1, True)):
        boxes = [Region(b, 20.0, False) for b in _decoys(img, px, n)]
        monkeypatch.setattr(cb, "board_regions", lambda *a, **k: list(boxes))
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
        assert (det.status == "found") == found, (n, det.status)
        if found:
            assert "board region" not in det.meta["detector"]
            assert np.median(np.linalg.norm(det.pixels - px, axis=1)) < 0.05


def test_wide_angle_classic_grid_is_the_last_resort(monkeypatch):
    # a classic grid beyond the tight limits but within a wide lens's (simulated by tighter
    # tight limits) is used when SB finds nothing; beyond both it is not
    import camchar.detect.chessboard as cb

    img = _views(1, seed=7)[0]
    px = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m).pixels
    real = cb.grid_is_regular
    monkeypatch.setattr(cb, "_sb", lambda *a, **k: None)
    for wide_ok in (True, False):
        def regular(p, cols, rows, max_ratio=cb.GRID_MAX_STEP_RATIO, max_turn_deg=cb.GRID_MAX_TURN_DEG):
            if max_ratio == cb.GRID_WIDE_STEP_RATIO:
                return wide_ok and real(p, cols, rows, max_ratio, max_turn_deg)
            return False  # every grid fails the tight limits
        monkeypatch.setattr(cb, "grid_is_regular", regular)
        det = detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
        assert (det.status == "found") == wide_ok
        if wide_ok:
            assert det.meta["detector"].endswith("(wide-angle grid)")
            assert np.median(np.linalg.norm(det.pixels - px, axis=1)) < 0.05


def _bfs_components(adj):
    """Connected components by breadth-first search, numbered by each one's lowest index."""
    lab = -np.ones(len(adj), int)
    k = 0
    for i in range(len(adj)):
        if lab[i] >= 0:
            continue
        lab[i], todo = k, [i]
        while todo:
            j = todo.pop()
            for m in np.flatnonzero(adj[j] & (lab < 0)):
                lab[m] = k
                todo.append(m)
        k += 1
    return lab


def test_components_match_a_breadth_first_search():
    from camchar.detect.locate import _components

    rng = np.random.default_rng(3)
    for _ in range(60):
        n = int(rng.integers(1, 120))
        a = rng.random((n, n)) < rng.uniform(0, 0.05)
        a = a | a.T
        np.fill_diagonal(a, False)
        assert np.array_equal(_components(a), _bfs_components(a))
    n = 300  # a long chain in shuffled order: the worst case for label propagation
    a = np.zeros((n, n), bool)
    i = np.arange(n - 1)
    a[i, i + 1] = a[i + 1, i] = True
    p = rng.permutation(n)
    a = a[p][:, p]
    assert np.array_equal(_components(a), np.zeros(n, int))


def test_board_region_tries_the_cheap_classic_first(monkeypatch):
    # the histogram-threshold classic pass finds this clean board, so SB never runs on it
    import camchar.detect.chessboard as cb

    img = _views(1, seed=2)[0]
    calls = []
    real_sb, real_classic = cb._sb, cb._classic
    monkeypatch.setattr(cb, "_sb", lambda *a, **k: calls.append("sb") or real_sb(*a, **k))
    monkeypatch.setattr(cb, "_classic", lambda *a, **k: calls.append(("classic", k.get("flags"))) or
                        real_classic(*a, **k))
    det = cb.detect_chessboard(img, BOARD.cols, BOARD.rows, BOARD.spacing_m)
    assert det.status == "found" and det.meta["detector"].startswith("findChessboardCorners+")
    assert calls == [("classic", 0)]


def _checker(img, x, y, nx, ny, side):
    for r in range(ny):
        for c in range(nx):
            if (r + c) % 2 == 0:
                img[y + side * r:y + side * (r + 1), x + side * c:x + side * (c + 1)] = 40


def test_a_group_too_small_for_the_board_comes_after_one_that_can_hold_it():
    # At the low threshold the 11 x 7-square pattern links 96 saddle points, which can hold a
    # 9 x 6 board's 54 corners; the 8 x 5-square patch links 52, nearer 54 but too few
    img = np.full((480, 640), 200, np.uint8)
    _checker(img, 40, 40, 11, 7, 20)  # top left
    _checker(img, 40, 330, 8, 5, 20)  # bottom
    gray = cv2.GaussianBlur(img, (0, 0), 1.0)
    pts, val = saddle_points(gray, 3 * BOARD.n_points)
    assert 0.6 * BOARD.n_points <= np.count_nonzero(pts[val > 0.15 * np.median(val[:27]), 1] > 300) < BOARD.n_points
    regions = [r for r in board_regions(gray, BOARD.n_points) if not r.large]
    assert len(regions) == 2
    assert regions[0].box[1] < 100 < regions[1].box[1]  # the group that can hold the board first
