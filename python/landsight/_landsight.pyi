"""Type stubs of landsight's compiled module."""

import os
from typing import Any, Literal, Mapping, Optional, Sequence, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

class Error(RuntimeError):
    """An error the landsight library reports; str(e) is its message."""

class BackendInfo(TypedDict):
    name: str
    compiled: bool
    available: bool
    stages: list[str]
    detail: str
    reason: Optional[str]

class FlowColumns(TypedDict, total=False):
    frame: int
    corners: int
    tracked: int
    inliers_u: int
    inliers_v: int
    eps_u: float
    eps_v: float
    eps: float
    div: float
    valid: bool
    threshold: float
    obstacle: Optional[bool]

class CellJudgement(TypedDict):
    row: int
    col: int
    eps_hat: float
    entropy: float
    novelty: Optional[float]
    obstacle: Optional[bool]

class Landing(TypedDict, total=False):
    row: int
    col: int
    index: int
    eps_hat: float
    safe: Optional[bool]
    offset_x_px: float
    offset_y_px: float
    move_x_m: float
    move_y_m: float

class Prediction(TypedDict, total=False):
    eps_hat: float
    entropy: float
    novelty: Optional[float]
    classifier: bool
    threshold: Optional[float]
    obstacle: Optional[bool]
    patches: int
    histogram: list[float]
    cells: list[CellJudgement]
    landing: Landing

Backend = Optional[str]
Image = npt.NDArray[np.uint8]
PathLike = Union[str, os.PathLike[str]]

def backends() -> list[BackendInfo]: ...
def preset_names() -> list[str]: ...
def corners(
    image: Image, threshold: int = 20, nonmax: bool = True, backend: Backend = None
) -> npt.NDArray[np.int32]: ...
def track(
    image0: Image,
    image1: Image,
    points: npt.ArrayLike,
    window: int = 21,
    levels: int = 3,
    backend: Backend = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint8]]: ...

class Flow:
    def __init__(
        self,
        preset: PathLike = "landsight",
        backend: Union[None, str, Mapping[str, Optional[str]]] = None,
        fps: Optional[float] = None,
        camera: Optional[Mapping[str, float]] = None,
        set: Optional[Mapping[str, Any]] = None,
        seed: int = 1,
    ) -> None: ...
    def process(
        self,
        frame: Image,
        gyro: Optional[Sequence[float]] = None,
        height: Optional[float] = None,
        velocity: Optional[Sequence[float]] = None,
        dt: Optional[float] = None,
    ) -> Optional[FlowColumns]: ...
    def reset(self) -> None: ...
    @property
    def frames(self) -> int: ...
    @property
    def fps(self) -> float: ...
    @property
    def preset(self) -> str: ...
    @property
    def backends(self) -> dict[str, str]: ...
    @property
    def device_resident(self) -> bool: ...

class Model:
    @staticmethod
    def load(path: PathLike) -> Model: ...
    def save(self, path: PathLike) -> None: ...
    @property
    def format(self) -> Literal["grey", "bgr", "yuv", "uyvy"]: ...
    @property
    def channels(self) -> int: ...
    @property
    def textons(self) -> int: ...
    @property
    def patch_size(self) -> int: ...
    @property
    def patches_per_image(self) -> int: ...
    @property
    def judges_every_position(self) -> bool: ...
    @property
    def classifier(self) -> bool: ...
    @property
    def roughness_threshold(self) -> Optional[float]: ...
    @property
    def appearance_threshold(self) -> Optional[float]: ...
    @property
    def reference_height_m(self) -> Optional[float]: ...
    @property
    def regression_features(self) -> Literal["histogram", "sqrt"]: ...
    @property
    def regression_target(self) -> Literal["linear", "log"]: ...
    @property
    def source(self) -> str: ...
    def describe(self) -> str: ...
    def predict(
        self,
        image: npt.NDArray[np.uint8],
        patches: Union[None, int, Literal["all"]] = None,
        grid: Union[None, str, tuple[int, int], Sequence[int]] = None,
        seed: int = 1,
        threshold: Optional[float] = None,
        height: Optional[float] = None,
        backend: Backend = None,
        preset: PathLike = "landsight",
        camera: Optional[Mapping[str, float]] = None,
    ) -> Prediction: ...
