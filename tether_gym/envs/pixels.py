"""Pixel work of the renderer that numpy does slowly: a frame's RGB copy of the canvas.

A strided numpy copy dropping the alpha channel takes 4 ms for a 960x540 frame (its inner loop
is three bytes long) and Pillow's conversion plus its bytes two fresh 1.5 MB buffers (each
page of which faults in on first touch: about 1 ms a buffer on these machines); this loop
writes the frame once, into the one buffer returned.
"""

from __future__ import annotations

import numpy as np

from tether_gym._numba import njit


@njit(cache=True, nogil=True)
def _drop_alpha(rgba, rgb):  # pragma: no cover - compiled
    height, width = rgb.shape[0], rgb.shape[1]
    for i in range(height):
        for j in range(width):
            rgb[i, j, 0] = rgba[i, j, 0]
            rgb[i, j, 1] = rgba[i, j, 1]
            rgb[i, j, 2] = rgba[i, j, 2]


def rgb_frame(rgba: np.ndarray) -> np.ndarray:
    """A new (H, W, 3) uint8 array of the (H, W, 4) uint8 ``rgba`` image's colour channels."""
    rgb = np.empty((rgba.shape[0], rgba.shape[1], 3), dtype=np.uint8)
    _drop_alpha(rgba, rgb)
    return rgb
