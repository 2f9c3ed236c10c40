"""landsight: the flow and appearance pipeline of a landing drone's downward camera.

Images are numpy uint8 arrays: grey (H, W), bgr (H, W, 3), uyvy (H, W, 2). C-contiguous arrays
(and row slices of them) are used in place, without a copy.

    import cv2, landsight
    grey = cv2.imread("frame.png", cv2.IMREAD_GRAYSCALE)
    landsight.corners(grey)            # int32 (N, 3): x, y, score, sorted by y then x
    landsight.backends()               # what this build has and what runs here

Errors the library reports (a bad parameter value, a corrupt model file, an unavailable
backend) raise landsight.Error (a RuntimeError) with its message; arguments of the wrong type or
shape raise TypeError or ValueError.
"""

from ._landsight import (
    Error,
    Flow,
    Model,
    __version__,
    backends,
    corners,
    preset_names,
    track,
)

__all__ = [
    "Error",
    "Flow",
    "Model",
    "__version__",
    "backends",
    "corners",
    "preset_names",
    "track",
]
