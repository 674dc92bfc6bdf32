"""A figure's pixels as a PNG file: the figures' own encoder, three times as fast as Pillow's here.

matplotlib's PNG files go through Pillow, which chooses a filter for each row (five tried) and
writes the alpha channel, opaque as it is in every figure here: 37 ms for a 1400 x 900 figure at
zlib level 1. :func:`png_file` writes the same pixels with no filter and, when every pixel is
opaque, without the alpha channel (colour type 2, RGB), compressed by zlib-ng (a dependency) at
level 6: about 12 ms, and files a fifth smaller (285 kB instead of 356 kB for the finishing
sample's tip figure); without zlib-ng, by zlib at level 1 (18 ms, 308 kB). The chunks: IHDR,
pHYs (the resolution), one IDAT, IEND (the PNG specification, ISO/IEC 15948).

>>> data = png_file(np.full((2, 3, 4), 255, np.uint8), 100)
>>> data[:8] == b"\\x89PNG\\r\\n\\x1a\\n", data[12:16], data[24:26]
(True, b'IHDR', b'\\x08\\x02')
"""

from __future__ import annotations

import io
import struct
import zlib

import numpy as np

try:  # zlib-ng: the same format, several times faster at a level
    from zlib_ng import zlib_ng as _deflate
    #: The compression level of the image data (zlib-ng's 6 as fast as zlib's 1, files smaller).
    ZLIB_LEVEL = 6
except ImportError:  # pragma: no cover - zlib-ng is a dependency
    _deflate = zlib
    ZLIB_LEVEL = 1

__all__ = ["png_file", "figure_png", "ZLIB_LEVEL"]
_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_METRES_PER_INCH = 0.0254


def _chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))


def png_file(rgba: np.ndarray, dpi: float, level: int = ZLIB_LEVEL) -> bytes:
    """The PNG file of an (h, w, 4) uint8 RGBA image, rows top first, at ``dpi`` [dots per inch]:
    RGB when every pixel is opaque (the alpha channel would say nothing), else RGBA; 8 bits a
    sample, each row unfiltered (filter type 0), deflated at ``level``."""
    a = np.asarray(rgba)
    if a.ndim != 3 or a.shape[2] != 4 or a.dtype != np.uint8:
        raise ValueError(f"png_file takes an (h, w, 4) uint8 array; got {a.shape} {a.dtype}")
    h, w, _ = a.shape
    opaque = bool((a[:, :, 3] == 255).all())
    pixels = a[:, :, :3] if opaque else a
    rows = np.empty((h, 1 + w * pixels.shape[2]), dtype=np.uint8)
    rows[:, 0] = 0  # (each row's filter type: none)
    rows[:, 1:].reshape(h, w, pixels.shape[2])[...] = pixels
    ppm = int(dpi / _METRES_PER_INCH + 0.5)  # (pixels per metre, as Pillow rounds them)
    return b"".join((
        _SIGNATURE,
        _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2 if opaque else 6, 0, 0, 0)),
        _chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)),
        _chunk(b"IDAT", _deflate.compress(rows, level)),
        _chunk(b"IEND", b""),
    ))


def figure_png(fig, dpi: float) -> bytes:
    """A matplotlib Figure drawn at ``dpi`` as its PNG file: the pixels ``savefig`` would write
    (its raw RGBA output, the same draw), encoded by :func:`png_file`."""
    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=dpi)
    w, h = (int(v) for v in fig.get_size_inches() * dpi)  # (Agg's canvas: its size truncated)
    data = np.frombuffer(buf.getbuffer(), dtype=np.uint8)
    if data.size != w * h * 4:  # pragma: no cover - a size that is not a whole number of pixels
        raise ValueError(f"the figure drew {data.size} bytes, not {w} x {h} RGBA pixels")
    return png_file(data.reshape(h, w, 4), dpi)
