"""The figures' PNG encoder: the pixels savefig's own PNG holds, RGB when opaque, readable by Pillow."""

import io

import numpy as np
import pytest
from PIL import Image

from orthoglide_cam.plots.draw import new_figure
from orthoglide_cam.plots.png import figure_png, png_file


def _decoded(data: bytes):
    im = Image.open(io.BytesIO(data))
    im.load()
    return im


def test_opaque_pixels_are_written_as_rgb_and_read_back_unchanged():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, size=(37, 51, 4), dtype=np.uint8)
    a[..., 3] = 255
    im = _decoded(png_file(a, 100))
    assert im.mode == "RGB" and im.size == (51, 37)
    assert np.array_equal(np.asarray(im), a[..., :3])
    assert im.info["dpi"] == pytest.approx((100, 100), abs=0.01)


def test_translucent_pixels_keep_the_alpha_channel():
    a = np.full((4, 6, 4), 200, dtype=np.uint8)
    a[1, 2, 3] = 17
    im = _decoded(png_file(a, 72))
    assert im.mode == "RGBA"
    assert np.array_equal(np.asarray(im), a)


def test_a_figure_has_the_pixels_of_savefig_png():
    fig = new_figure((3.0, 2.0))
    ax = fig.add_subplot()
    ax.plot([0, 1, 2], [0, 1, 0.5], label="a line")
    ax.fill_between([0, 1, 2], [0, 0.2, 0.1], alpha=0.4)
    ax.legend()
    ax.set_xlabel("time t [s]")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    want = np.asarray(_decoded(buf.getvalue()))
    got = _decoded(figure_png(fig, 100))
    assert got.size == (300, 200)
    assert (want[..., 3] == 255).all()  # (an opaque figure: written as RGB)
    assert np.array_equal(np.asarray(got), want[..., :3])


def test_anything_but_an_rgba_byte_image_is_refused():
    with pytest.raises(ValueError, match="uint8"):
        png_file(np.zeros((4, 4, 3), dtype=np.uint8), 100)
    with pytest.raises(ValueError, match="uint8"):
        png_file(np.zeros((4, 4, 4)), 100)
