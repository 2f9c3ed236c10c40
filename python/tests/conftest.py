"""Shared fixtures of the landsight Python tests.

- LANDSIGHT_CLI: path of the `landsight` binary (build/landsight); the tests that compare with
  the command fail, saying so, when it is not set.
- Real data: ../shared/data beside the repository (LANDSIGHT_SHARED_DATA overrides); the tests
  that read it are skipped, with a message, when it is absent.
- LANDSIGHT_REQUIRE_BACKENDS=scalar,avx2,...: a listed backend that is unavailable fails the
  backend tests instead of skipping them (as in the C++ tests).
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import landsight

REPO = pathlib.Path(__file__).resolve().parents[2]


def shared_data() -> pathlib.Path:
    return pathlib.Path(os.environ.get("LANDSIGHT_SHARED_DATA", REPO.parent / "shared" / "data"))


@pytest.fixture(scope="session")
def ris_frames() -> list:
    """The ris-downward frames (320x240 grey PNGs), sorted."""
    folder = shared_data() / "ris-downward" / "frames"
    frames = sorted(folder.glob("*.png"))
    if not frames:
        pytest.skip(f"real data not found: {folder} (the shared data set beside the repository)")
    return frames


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    """The landsight command to compare with."""
    value = os.environ.get("LANDSIGHT_CLI")
    if not value:
        pytest.fail("set LANDSIGHT_CLI to the landsight binary (e.g. LANDSIGHT_CLI=build/landsight): "
                    "these tests compare the module with the command", pytrace=False)
    path = pathlib.Path(value).resolve()
    if not (path.is_file() and os.access(path, os.X_OK)):
        pytest.fail(f"LANDSIGHT_CLI={value}: no executable there (build it: cmake --build --preset "
                    "default --target landsight)", pytrace=False)
    return path


def run_cli(cli_path, *args, cwd=None) -> str:
    """Runs the command; its stdout. A non-zero exit fails the test with its stderr."""
    r = subprocess.run([str(cli_path), *map(str, args)], capture_output=True, text=True, cwd=cwd)
    if r.returncode != 0:
        pytest.fail(f"landsight {' '.join(map(str, args))} exited {r.returncode}: {r.stderr}")
    return r.stdout


def required_backends() -> set:
    return {b for b in os.environ.get("LANDSIGHT_REQUIRE_BACKENDS", "").split(",") if b}


def backend_or_skip(name: str, stage: str) -> None:
    """Skips (or, when required, fails) unless `name` has a usable port of `stage` here."""
    info = {b["name"]: b for b in landsight.backends()}[name]
    if not info["available"] or stage not in info["stages"]:
        why = info["reason"] or f"no {stage} port"
        if name in required_backends():
            pytest.fail(f"backend {name} is listed in LANDSIGHT_REQUIRE_BACKENDS but unavailable: {why}")
        pytest.skip(f"backend {name} unavailable here: {why}")


NON_SCALAR = ["sse41", "avx2", "neon", "opencl"]


def read_grey(path) -> np.ndarray:
    cv2 = pytest.importorskip("cv2", reason="opencv-python-headless reads the image files")
    image = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    assert image is not None, path
    return image
