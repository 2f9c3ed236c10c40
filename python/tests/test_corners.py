"""landsight.corners: FAST-9 against cv2.FAST, every backend against scalar, array layouts, errors."""

import numpy as np
import pytest

import landsight
from conftest import NON_SCALAR, backend_or_skip, read_grey

cv2 = pytest.importorskip("cv2", reason="opencv-python-headless is the reference (pip install opencv-python-headless)")


def cv_fast(image, threshold, nonmax):
    """cv2.FAST's corners as (N, 3) x, y, score sorted by (y, x); score 0 without NMS (OpenCV
    computes it only for the suppression)."""
    detector = cv2.FastFeatureDetector_create(threshold, nonmax, cv2.FastFeatureDetector_TYPE_9_16)
    rows = sorted((int(k.pt[1]), int(k.pt[0]), int(round(k.response))) for k in detector.detect(image))
    return np.array([(x, y, s) for y, x, s in rows], dtype=np.int32).reshape(-1, 3)


def synthetic_images():
    rng = np.random.default_rng(7)
    noise = rng.integers(0, 256, size=(97, 131), dtype=np.uint8)
    # Blocks of one value: every block corner's neighbours have its score, so non-maximum
    # suppression (strictly greater) keeps none of them; ties must be handled as cv2 does.
    blocks = np.full((120, 160), 40, dtype=np.uint8)
    for i in range(6):
        for j in range(8):
            if (i + j) % 2 == 0:
                blocks[10 + 17 * i:22 + 17 * i, 5 + 19 * j:18 + 19 * j] = 90 + 20 * ((i * 3 + j) % 7)
    # The same with texture: the plateaus of equal scores (all suppressed) broken up.
    textured = (blocks + rng.integers(0, 8, size=blocks.shape)).astype(np.uint8)
    ramp = np.add.outer(np.arange(64), np.arange(80)).astype(np.uint8)
    ramp[20:30, 30:40] = 255
    return {"noise": noise, "blocks": blocks, "textured": textured, "ramp": ramp, "flat": np.full((16, 16), 128, np.uint8)}


@pytest.mark.parametrize("name", ["noise", "blocks", "textured", "ramp", "flat"])
@pytest.mark.parametrize("threshold", [1, 10, 20, 60])
def test_synthetic_equal_to_cv2(name, threshold):
    image = synthetic_images()[name]
    got = landsight.corners(image, threshold=threshold)
    assert got.dtype == np.int32 and got.ndim == 2 and got.shape[1] == 3
    np.testing.assert_array_equal(got, cv_fast(image, threshold, True))
    if name in ("noise", "textured"):
        assert len(got) > 0
    if name == "blocks":
        assert len(landsight.corners(image, threshold=threshold, nonmax=False)) > 0


@pytest.mark.parametrize("threshold", [20, 40])
def test_without_nonmax_equal_to_cv2_positions(threshold):
    image = synthetic_images()["noise"]
    got = landsight.corners(image, threshold=threshold, nonmax=False)
    want = cv_fast(image, threshold, False)
    np.testing.assert_array_equal(got[:, :2], want[:, :2])
    # cv2 reports no score without NMS; the NMS result's scores are a subset of these.
    with_nms = landsight.corners(image, threshold=threshold, nonmax=True)
    scores = {(x, y): s for x, y, s in got}
    assert all(scores[(x, y)] == s for x, y, s in with_nms)


def test_real_frames_equal_to_cv2(ris_frames):
    total = 0
    for path in ris_frames[::150]:
        image = read_grey(path)
        for threshold in (10, 20, 35):
            got = landsight.corners(image, threshold=threshold)
            np.testing.assert_array_equal(got, cv_fast(image, threshold, True), err_msg=f"{path.name} t={threshold}")
            total += len(got)
    assert total > 100


@pytest.mark.parametrize("backend", NON_SCALAR)
def test_every_backend_equal_to_scalar(backend, ris_frames):
    backend_or_skip(backend, "fast")
    images = list(synthetic_images().values()) + [read_grey(p) for p in ris_frames[::200]]
    for image in images:
        for nonmax in (True, False):
            want = landsight.corners(image, threshold=15, nonmax=nonmax, backend="scalar")
            got = landsight.corners(image, threshold=15, nonmax=nonmax, backend=backend)
            np.testing.assert_array_equal(got, want)


def test_views_and_copies_give_the_same_corners():
    big = synthetic_images()["noise"]
    sub = big[5:90, 3:120]  # a view: row stride 131, odd width 117
    assert not sub.flags.c_contiguous
    want = landsight.corners(np.ascontiguousarray(sub))
    np.testing.assert_array_equal(landsight.corners(sub), want)
    np.testing.assert_array_equal(landsight.corners(np.asfortranarray(sub)), want)  # copied
    np.testing.assert_array_equal(landsight.corners(sub[:, :, np.newaxis]), want)  # (H, W, 1)
    # Every other column and a flipped image: no row-packed layout, so copied.
    np.testing.assert_array_equal(landsight.corners(big[:, ::2]), landsight.corners(big[:, ::2].copy()))
    np.testing.assert_array_equal(landsight.corners(big[::-1]), landsight.corners(big[::-1].copy()))
    read_only = sub.copy()
    read_only.setflags(write=False)
    np.testing.assert_array_equal(landsight.corners(read_only), want)


def test_bad_arguments():
    image = synthetic_images()["noise"]
    with pytest.raises(TypeError, match="dtype uint8, got float32"):
        landsight.corners(image.astype(np.float32))
    with pytest.raises(TypeError, match="numpy uint8 array, got list"):
        landsight.corners(image.tolist())
    with pytest.raises(ValueError, match=r"2-D \(height, width\) array, got shape \(97, 131, 3\)"):
        landsight.corners(np.zeros((97, 131, 3), np.uint8))
    with pytest.raises(ValueError, match=r"got shape \(5,\)"):
        landsight.corners(np.zeros(5, np.uint8))
    with pytest.raises(landsight.Error, match="fast.threshold") as e:
        landsight.corners(image, threshold=0)
    assert isinstance(e.value, RuntimeError)
    with pytest.raises(landsight.Error, match="unknown backend 'fastest'"):
        landsight.corners(image, backend="fastest")
    with pytest.raises(TypeError, match="backend must be None or a name"):
        landsight.corners(image, backend=3)
    with pytest.raises(landsight.Error, match="7x7"):
        landsight.corners(np.zeros((6, 30), np.uint8))
