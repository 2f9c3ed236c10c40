"""landsight.track: a known sub-pixel shift, the `landsight track` command, every backend."""

import numpy as np
import pytest

import landsight
from conftest import NON_SCALAR, backend_or_skip, read_grey, run_cli


def textured(shape, dx=0.0, dy=0.0, seed=3):
    """A smooth random texture (sum of sinusoids, periods 9..40 px) whose content is moved by
    (dx, dy) px: pixel (x, y) shows the pattern at (x - dx, y - dy)."""
    rng = np.random.default_rng(seed)
    h, w = shape
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    x -= dx
    y -= dy
    value = np.zeros(shape)
    for _ in range(12):
        period = rng.uniform(9, 40)
        angle = rng.uniform(0, np.pi)
        phase = rng.uniform(0, 2 * np.pi)
        k = 2 * np.pi / period
        value += np.cos(k * (np.cos(angle) * x + np.sin(angle) * y) + phase)
    value = 128 + 110 * value / np.abs(value).max()
    return np.clip(np.round(value), 0, 255).astype(np.uint8)


GRID = np.array([(x, y) for y in range(30, 200, 20) for x in range(30, 280, 20)], dtype=np.float32)


@pytest.mark.parametrize("shift", [(0.3, -0.45), (2.6, 1.2), (-7.25, 4.5)])
def test_known_subpixel_shift(shift):
    dx, dy = shift
    image0 = textured((240, 320))
    image1 = textured((240, 320), dx, dy)
    positions, status = landsight.track(image0, image1, GRID)
    assert positions.dtype == np.float32 and positions.shape == GRID.shape
    assert status.dtype == np.uint8 and status.shape == (len(GRID),)
    assert status.all()
    error = np.abs(positions - GRID - np.array([dx, dy], np.float32))
    print(f"shift {shift}: worst error {error.max():.4f} px, median {np.median(error):.4f} px")
    assert np.median(error) < 0.02
    assert error.max() < 0.1


def test_points_leaving_the_image_are_lost():
    image = textured((120, 160))
    positions, status = landsight.track(image, image, [[80, 60], [-30, 60], [80, 500]])
    np.testing.assert_array_equal(status, [1, 0, 0])
    np.testing.assert_allclose(positions[0], [80, 60], atol=1e-3)


def test_empty_points():
    image = textured((60, 80))
    positions, status = landsight.track(image, image, np.zeros((0, 2)))
    assert positions.shape == (0, 2) and status.shape == (0,)


def test_equal_to_the_command(cli, ris_frames, tmp_path):
    image0, image1 = ris_frames[40], ris_frames[42]
    points = landsight.corners(read_grey(image0), threshold=25)[::3, :2].astype(np.float32) + 0.25
    with open(tmp_path / "points.csv", "w") as f:
        f.write("x,y\n")
        for x, y in points:
            f.write(f"{x:.4f},{y:.4f}\n")
    for window, levels in ((21, 3), (15, 1)):
        out = run_cli(cli, "track", image0, image1, "--points", tmp_path / "points.csv",
                      "--window", window, "--levels", levels)
        rows = np.loadtxt(out.splitlines()[1:], delimiter=",", ndmin=2)
        positions, status = landsight.track(read_grey(image0), read_grey(image1), points,
                                            window=window, levels=levels)
        np.testing.assert_array_equal(status, rows[:, 4].astype(np.uint8))
        assert status.mean() > 0.9
        ok = status == 1
        # The command prints 4 decimals.
        np.testing.assert_allclose(positions[ok], rows[ok, 2:4], atol=6e-5, rtol=0)


@pytest.mark.parametrize("backend", NON_SCALAR)
def test_every_backend_equal_to_scalar(backend, ris_frames):
    backend_or_skip(backend, "lk")
    image0, image1 = read_grey(ris_frames[100]), read_grey(ris_frames[103])
    points = landsight.corners(image0)[:, :2].astype(np.float32)
    want_xy, want_status = landsight.track(image0, image1, points, backend="scalar")
    # Sub-image views with odd widths go through the stride.
    got_xy, got_status = landsight.track(image0[:, :317], image1[:, :317], points, backend=backend)
    ref_xy, ref_status = landsight.track(image0[:, :317].copy(), image1[:, :317].copy(), points, backend="scalar")
    for xy, st, rxy, rst in ((got_xy, got_status, ref_xy, ref_status),
                             landsight.track(image0, image1, points, backend=backend) + (want_xy, want_status)):
        agree = st == rst
        assert agree.mean() >= 0.99
        both = agree & (st == 1)
        deviation = np.abs(xy[both] - rxy[both]).max()
        print(f"{backend}: worst deviation {deviation:.2e} px over {both.sum()} points")
        assert deviation <= 0.01


def test_bad_arguments():
    image = textured((60, 80))
    with pytest.raises(ValueError, match=r"differ in shape: \(60, 80\) and \(60, 81\)"):
        landsight.track(image, np.zeros((60, 81), np.uint8), GRID)
    with pytest.raises(ValueError, match=r"points must have shape \(N, 2\)"):
        landsight.track(image, image, np.zeros((4, 3)))
    with pytest.raises(ValueError, match="not a valid position"):
        landsight.track(image, image, [[1.0, float("nan")]])
    with pytest.raises(landsight.Error, match="lk.window"):
        landsight.track(image, image, GRID, window=20)
    with pytest.raises(landsight.Error, match="lk.levels"):
        landsight.track(image, image, GRID, levels=9)
    with pytest.raises(TypeError, match="image1 must have dtype uint8"):
        landsight.track(image, image.astype(np.int16), GRID)
