"""landsight.Flow on a real sequence against `landsight flow`'s CSV; overrides, gyro, errors."""

import csv
import io

import numpy as np
import pytest

import landsight
from conftest import read_grey, run_cli

FRAMES = 40  # of the ris-downward sequence: 39 pairs


@pytest.fixture(scope="module")
def sequence(ris_frames, tmp_path_factory):
    """The first FRAMES frames in a folder of their own (links), and the frames as arrays."""
    folder = tmp_path_factory.mktemp("ris") / "frames"
    folder.mkdir()
    for path in ris_frames[:FRAMES]:
        (folder / path.name).symlink_to(path)
    return folder, [read_grey(p) for p in ris_frames[:FRAMES]], [int(p.stem) for p in ris_frames[:FRAMES]]


def cli_rows(text):
    rows = list(csv.DictReader(io.StringIO(text)))
    assert rows, text
    return rows


def assert_rows_equal(cli_csv, ours, numbers):
    rows = cli_rows(cli_csv)
    assert list(rows[0].keys()) == ["frame", "corners", "tracked", "inliers_u", "inliers_v",
                                    "eps_u", "eps_v", "eps", "div", "valid"]
    assert len(rows) == len(ours)
    for want, got in zip(rows, ours):
        assert list(got.keys())[:10] == list(want.keys())
        assert numbers[got["frame"]] == int(want["frame"])
        for key in ("corners", "tracked", "inliers_u", "inliers_v"):
            assert got[key] == int(want[key]), (want["frame"], key)
        assert got["valid"] == (want["valid"] == "1")
        for key in ("eps_u", "eps_v", "eps", "div"):
            # The command prints 6 decimals.
            assert got[key] == pytest.approx(float(want[key]), abs=6e-7, rel=0), (want["frame"], key)


def run_flow(flow, frames, **per_frame):
    out = []
    for i, frame in enumerate(frames):
        kwargs = {k: v[i] for k, v in per_frame.items() if v[i] is not None}
        r = flow.process(frame, **kwargs)
        if i == 0:
            assert r is None
        else:
            out.append(r)
    return out


def test_equal_to_the_command(cli, sequence):
    folder, frames, numbers = sequence
    ours = run_flow(landsight.Flow(), frames)
    assert_rows_equal(run_cli(cli, "flow", folder), ours, numbers)
    assert sum(r["valid"] for r in ours) > len(ours) * 0.8
    assert all(r["corners"] == 25 for r in ours)
    # The frame given as a row slice of a larger buffer: the same rows.
    padded = [np.pad(f, ((0, 0), (3, 5)))[:, 3:-5] for f in frames]
    assert not padded[0].flags.c_contiguous
    assert run_flow(landsight.Flow(), padded) == ours


def test_overrides_seed_and_fps_equal_to_the_command(cli, sequence):
    folder, frames, numbers = sequence
    sets = {"fast.threshold": 30, "select.grid_cols": 1, "select.grid_rows": 1,
            "fit.model": "linear", "fast.nonmax": True}
    flow = landsight.Flow(preset="paper", set=sets, camera={"fx": 235.5, "fy": 235.5}, fps=30, seed=5)
    assert flow.fps == 30 and flow.preset == "paper"
    ours = run_flow(flow, frames)
    args = ["flow", folder, "--fps", 30, "--seed", 5, "--set", "camera.fx=235.5", "--set", "camera.fy=235.5"]
    for key, value in sets.items():
        args += ["--set", f"{key}={str(value).lower()}"]
    assert_rows_equal(run_cli(cli, *args), ours, numbers)
    # The divergence is in 1/s: half the frame rate, half the divergence of the same pair.
    baseline = run_flow(landsight.Flow(set=sets, camera={"fx": 235.5, "fy": 235.5}, fps=60, seed=5), frames)
    for a, b in zip(ours, baseline):
        assert a["eps"] == b["eps"]
        assert a["div"] == pytest.approx(b["div"] / 2, rel=1e-12, abs=1e-15)


def test_log_times_and_gyro_equal_to_the_command(cli, sequence, tmp_path):
    folder, frames, numbers = sequence
    rng = np.random.default_rng(11)
    times = np.cumsum(rng.uniform(0.8, 1.2, len(frames)) / 60)
    gyro = rng.normal(0, 0.2, (len(frames), 3))
    with open(tmp_path / "log.csv", "w") as f:
        f.write("frame,time,gyro_x,gyro_y,gyro_z\n")
        for n, t, g in zip(numbers, times, gyro):
            f.write(f"{n},{float(t)!r},{float(g[0])!r},{float(g[1])!r},{float(g[2])!r}\n")
    # What the command does with the log: dt from the two frames' times, the mean of their rates.
    dts = [None] + [times[i] - times[i - 1] for i in range(1, len(frames))]
    rates = [None] + [tuple((gyro[i - 1] + gyro[i]) / 2) for i in range(1, len(frames))]
    ours = run_flow(landsight.Flow(), frames, dt=dts, gyro=rates)
    assert_rows_equal(run_cli(cli, "flow", folder, "--log", tmp_path / "log.csv"), ours, numbers)
    plain = run_flow(landsight.Flow(), frames)
    assert any(a["eps"] != b["eps"] for a, b in zip(ours, plain))  # the de-rotation did something


def test_threshold_from_height_and_velocity(sequence):
    _, frames, _ = sequence
    flow = landsight.Flow(camera={"fx": 200.0})
    assert flow.process(frames[0], height=1.0, velocity=(0.3, 0.4, 0.0)) is None
    r = flow.process(frames[1], height=1.0, velocity=(0.3, 0.4, 0.0), dt=0.02)
    # Paper eq. 8: V f dh / (h (h - dh)) per second, divided by the frame rate 1/dt.
    assert r["threshold"] == pytest.approx(0.5 * 200.0 * 0.03 / (1.0 * 0.97) * 0.02, rel=1e-12)
    assert r["obstacle"] == (r["eps"] > r["threshold"] if r["valid"] else None)
    assert "threshold" not in flow.process(frames[2])


def test_state_and_reset(sequence):
    _, frames, _ = sequence
    flow = landsight.Flow(backend="scalar")
    assert flow.backends == {"fast": "scalar", "lk": "scalar", "fit": "scalar"}
    assert not flow.device_resident
    first = run_flow(flow, frames[:3])
    assert flow.frames == 3
    flow.reset()
    assert flow.frames == 0
    assert run_flow(flow, frames[:3]) == first
    # After reset a sequence of another size is fine.
    flow.reset()
    assert flow.process(frames[0][:100, :120]) is None


def test_errors(sequence):
    _, frames, _ = sequence
    with pytest.raises(landsight.Error, match="unknown key 'fast.nosuch'"):
        landsight.Flow(set={"fast.nosuch": 1})
    with pytest.raises(landsight.Error, match="fast.threshold"):
        landsight.Flow(set={"fast.threshold": 0})
    with pytest.raises(landsight.Error, match="unknown preset|nosuch"):
        landsight.Flow(preset="nosuch")
    with pytest.raises(ValueError, match="camera: unknown key 'f'"):
        landsight.Flow(camera={"f": 300.0})
    with pytest.raises(landsight.Error, match="camera.fps"):
        landsight.Flow(fps=0)
    with pytest.raises(ValueError, match="unknown stage 'texton'"):
        landsight.Flow(backend={"texton": "scalar"})
    flow = landsight.Flow()
    flow.process(frames[0])
    with pytest.raises(ValueError, match=r"frame has shape \(240, 319\), the frames before it \(240, 320\)"):
        flow.process(frames[1][:, :319])
    with pytest.raises(ValueError, match="dt = -1"):
        flow.process(frames[1], dt=-1.0)
    with pytest.raises(ValueError, match="gyro must have 3 numbers"):
        flow.process(frames[1], gyro=(0.1, 0.2))
    with pytest.raises(ValueError, match="height and velocity go together"):
        flow.process(frames[1], height=1.0)
    with pytest.raises(landsight.Error, match="height"):
        flow.process(frames[1], height=0.01, velocity=(1, 0, 0))
    with pytest.raises(TypeError, match="dtype uint8"):
        flow.process(frames[1].astype(float))
