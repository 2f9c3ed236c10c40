"""landsight.Model: predict against `landsight predict --json` with models the command trained on
its sample flight, every texton backend against scalar, model files, errors."""

import csv
import io
import json

import numpy as np
import pytest

import landsight
from conftest import NON_SCALAR, backend_or_skip, run_cli

cv2 = pytest.importorskip("cv2", reason="opencv-python-headless reads the image files")


@pytest.fixture(scope="module")
def flight(cli, tmp_path_factory):
    """The sample flight and models trained on it by `landsight train` in three pixel formats.
    As in the command's own test: the median eps* of the flight as the fixed threshold, so that
    both classes of the Naive Bayes have samples."""
    root = tmp_path_factory.mktemp("flight")
    run_cli(cli, "sample", root / "flight", "--frames", 80)
    rows = list(csv.DictReader(io.StringIO(run_cli(cli, "flow", root / "flight" / "frames"))))
    eps = sorted(float(r["eps"]) for r in rows if r["valid"] == "1")
    assert len(eps) > 40
    median = eps[len(eps) // 2]
    models = {}
    for fmt in ("bgr", "grey", "uyvy"):
        models[fmt] = root / f"{fmt}.lsm"
        run_cli(cli, "train", root / "flight" / "frames", "-o", models[fmt],
                "--set", "ssl.dictionary_frames=10", "--set", "ssl.min_samples=20",
                "--set", f"ssl.fixed_threshold={median!r}", "--set", "ssl.min_threshold=0",
                "--set", f"ssl.format={fmt}")
    return root, models


def uyvy_frame(grey, seed=5):
    """A raw UYVY frame (H, W, 2): chroma bytes (random, U on even columns, V on odd), luma."""
    rng = np.random.default_rng(seed)
    out = np.empty(grey.shape + (2,), np.uint8)
    out[:, :, 0] = rng.integers(60, 200, size=grey.shape, dtype=np.uint8)
    out[:, :, 1] = grey
    return out


CASES = [
    ({}, []),
    ({"patches": 50, "seed": 3, "grid": "3x3", "height": 2.0},
     ["--patches", 50, "--seed", 3, "--grid", "3x3", "--height", 2.0]),
    ({"patches": "all", "grid": (2, 4), "threshold": 0.05}, ["--patches", "all", "--grid", "2x4", "--threshold", 0.05]),
    ({"patches": 10, "grid": [1, 1], "threshold": 1e9, "height": 0.5},
     ["--patches", 10, "--grid", "1x1", "--threshold", 1e9, "--height", 0.5]),
]


def expect_landing_rule(got, weight=0.5):
    """The landing cell by the landsight preset's rule, worked out from the cells: among the cells
    below the threshold, the lowest risk = eps-hat + weight x the roughest neighbour's eps-hat."""
    cells = got["cells"]
    at = {(c["row"], c["col"]): c["eps_hat"] for c in cells}

    def risk(c):
        near = [at[(r, k)] for r in range(c["row"] - 1, c["row"] + 2) for k in range(c["col"] - 1, c["col"] + 2)
                if (r, k) in at and (r, k) != (c["row"], c["col"])]
        return c["eps_hat"] + (weight * max(near) if near else 0.0)

    threshold = got["threshold"]
    safe = [i for i, c in enumerate(cells) if threshold is None or c["eps_hat"] < threshold]
    pool = safe or list(range(len(cells)))
    best = min(pool, key=lambda i: (risk(cells[i]), i))
    assert got["landing"]["index"] == best
    assert got["landing"]["eps_hat"] == cells[best]["eps_hat"]
    assert got["landing"]["risk"] == pytest.approx(risk(cells[best]), rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("fmt", ["bgr", "grey", "uyvy"])
@pytest.mark.parametrize("case", range(len(CASES)))
def test_equal_to_the_command(cli, flight, fmt, case, tmp_path):
    root, models = flight
    model = landsight.Model.load(models[fmt])
    assert model.format == fmt and model.classifier
    kwargs, args = CASES[case]
    path = root / "flight" / "frames" / "00070.png"
    grey = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if fmt == "uyvy":
        frame = uyvy_frame(grey)
        path = tmp_path / "frame.uyvy"
        path.write_bytes(frame.tobytes())
        args = args + ["--size", f"{grey.shape[1]}x{grey.shape[0]}"]
    elif fmt == "bgr":
        frame = cv2.imread(str(path), cv2.IMREAD_COLOR)
    else:
        frame = grey
    want = json.loads(run_cli(cli, "predict", path, "--model", models[fmt], "--json", *args))
    got = model.predict(frame, **kwargs)
    assert got == want
    assert ("cells" in got) == ("grid" in kwargs)
    if "grid" in kwargs:
        expect_landing_rule(got)
        # The paper's preset: the lowest cell.
        paper = model.predict(frame, preset="paper", **kwargs)
        assert paper["landing"]["eps_hat"] == min(c["eps_hat"] for c in paper["cells"])
        expect_landing_rule(paper, weight=0.0)
    assert sum(got["histogram"]) == pytest.approx(1.0, abs=1e-5)


@pytest.mark.parametrize("backend", NON_SCALAR)
def test_every_backend_equal_to_scalar(flight, backend):
    backend_or_skip(backend, "texton")
    _, models = flight
    model = landsight.Model.load(models["bgr"])
    image = cv2.imread(str(flight[0] / "flight" / "frames" / "00033.png"), cv2.IMREAD_COLOR)
    for kwargs in ({"grid": "3x3"}, {"patches": "all", "grid": (4, 2)}, {"patches": 200}):
        assert model.predict(image, backend=backend, **kwargs) == model.predict(image, backend="scalar", **kwargs)
    # A view into a larger buffer: the same result as its copy.
    view = image[10:200, 7:301]
    assert model.predict(view, grid="2x2") == model.predict(np.ascontiguousarray(view), grid="2x2")


def test_model_file(cli, flight, tmp_path):
    _, models = flight
    model = landsight.Model.load(models["bgr"])
    assert model.describe() == run_cli(cli, "model", "info", models["bgr"])
    # Trained with the default preset (landsight: 50 textons, 250 patches per image), bgr frames.
    assert (model.textons, model.channels, model.patches_per_image) == (50, 3, 250)
    assert model.roughness_threshold is not None and model.roughness_threshold > 0
    # The obstacle threshold on eps-hat chosen on the training samples, the one predict applies.
    assert model.appearance_threshold is not None
    assert model.predict(np.zeros((240, 320, 3), np.uint8))["threshold"] == model.appearance_threshold
    # What the regression is linear in and what it learnt: the landsight preset's q and log(eps* + c).
    assert (model.regression_features, model.regression_target) == ("histogram", "log")
    # It judges every patch position by default (ssl.judge); K random patches on request.
    assert model.judges_every_position
    image = np.zeros((240, 320, 3), np.uint8)
    assert model.predict(image)["patches"] == (320 - 5) * (240 - 5)
    assert model.predict(image, patches=250)["patches"] == 250
    model.save(tmp_path / "copy.lsm")
    assert (tmp_path / "copy.lsm").read_bytes() == models["bgr"].read_bytes()


def test_errors(flight, tmp_path):
    _, models = flight
    model = landsight.Model.load(models["bgr"])
    grey = np.zeros((240, 320), np.uint8)
    image = np.zeros((240, 320, 3), np.uint8)
    with pytest.raises(ValueError, match=r"model judges bgr images\) must be a 3-D \(height, width, 3\) array, got shape \(240, 320\)"):
        model.predict(grey)
    with pytest.raises(ValueError, match=r"model judges grey images\) must be a 2-D"):
        landsight.Model.load(models["grey"]).predict(image)
    with pytest.raises(ValueError, match=r"uyvy images\) must be a 3-D \(height, width, 2\)"):
        landsight.Model.load(models["uyvy"]).predict(image)
    with pytest.raises(ValueError, match="patches = 0 is invalid"):
        model.predict(image, patches=0)
    with pytest.raises(ValueError, match="'every'"):
        model.predict(image, patches="every")
    with pytest.raises(TypeError, match="patches must be an int, got bool"):
        model.predict(image, patches=True)
    with pytest.raises(ValueError, match="'3by3'"):
        model.predict(image, grid="3by3")
    with pytest.raises(ValueError, match="grid 0x3 is invalid"):
        model.predict(image, grid=(0, 3))
    with pytest.raises(ValueError, match="height = -1"):
        model.predict(image, height=-1.0)
    with pytest.raises(landsight.Error, match="smaller than"):
        model.predict(image, grid=(100, 100))
    with pytest.raises(landsight.Error, match="smaller than|patch"):
        model.predict(np.zeros((4, 4, 3), np.uint8))
    with pytest.raises(landsight.Error, match="nosuch.lsm"):
        landsight.Model.load(tmp_path / "nosuch.lsm")
    (tmp_path / "junk.lsm").write_bytes(b"not a model at all, just bytes")
    with pytest.raises(landsight.Error, match="not a landsight model"):
        landsight.Model.load(tmp_path / "junk.lsm")
    truncated = models["bgr"].read_bytes()[:-100]
    (tmp_path / "cut.lsm").write_bytes(truncated)
    with pytest.raises(landsight.Error, match="truncated"):
        landsight.Model.load(str(tmp_path / "cut.lsm"))
