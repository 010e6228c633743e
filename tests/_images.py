"""Decoding the PNGs and GIFs the product writes, so tests check what is drawn, not only a file's signature.

Every helper decodes the whole image (a truncated file fails here) and
returns RGB pixels as ``int`` arrays of shape (height, width, 3).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from PIL import Image

from biped.viz.stick import LEG_COLORS

#: The stick figure's leg colours as 0-255 RGB (right red, left blue).
LEG_RGB = {side: np.array([round(255 * c) for c in to_rgb(colour)]) for side, colour in LEG_COLORS.items()}


def png_pixels(path: Path, *, size: tuple[int, int] | None = None) -> np.ndarray:
    """The RGB pixels of the PNG at ``path``, checking that it is a PNG (of ``size`` = (width, height), if given)."""
    with Image.open(path) as image:
        assert image.format == "PNG", f"{path} is {image.format}, not PNG"
        if size is not None:
            assert abs(image.size[0] - size[0]) <= 1 and abs(image.size[1] - size[1]) <= 1, (image.size, size)
        return np.asarray(image.convert("RGB"), dtype=int)


def gif_frames(path: Path) -> list[np.ndarray]:
    """Every frame of the GIF at ``path``, as RGB pixels."""
    frames = []
    with Image.open(path) as image:
        assert image.format == "GIF", f"{path} is {image.format}, not GIF"
        for k in range(image.n_frames):
            image.seek(k)
            frames.append(np.asarray(image.convert("RGB"), dtype=int))
    return frames


def colour_mask(pixels: np.ndarray, rgb, *, tolerance: int = 40) -> np.ndarray:
    """(H, W) True where a pixel is within ``tolerance`` of ``rgb`` in every channel."""
    return np.all(np.abs(pixels - np.asarray(rgb)) <= tolerance, axis=-1)


def ink_fraction(pixels: np.ndarray) -> float:
    """The fraction of pixels that are not (near) white: how much of the canvas is drawn on."""
    return float((pixels.min(axis=-1) < 235).mean())


def assert_drawn(pixels: np.ndarray, *, min_ink: float = 0.01, max_ink: float = 0.9, min_colours: int = 8) -> None:
    """Something is drawn: neither a blank nor a flooded canvas, and more than a few colours (text, lines, fills)."""
    ink = ink_fraction(pixels)
    assert min_ink <= ink <= max_ink, f"{ink:.3f} of the image is drawn on"
    colours = np.unique(pixels.reshape(-1, 3), axis=0).shape[0]
    assert colours >= min_colours, f"only {colours} colours"


def leg_columns(pixels: np.ndarray, side: str) -> np.ndarray:
    """The columns that hold pixels of leg ``side``'s colour."""
    return np.flatnonzero(colour_mask(pixels, LEG_RGB[side], tolerance=30).any(axis=0))
