"""EXR files through the openexr package: exact round trips, Mitsuba's files, clear errors."""

import numpy as np
import pytest

from scatterlab import ScatterLabError
from scatterlab.exr import read_exr, write_exr


def test_float32_rgb_round_trips_bit_for_bit(tmp_path):
    image = np.random.default_rng(3).normal(0.0, 10.0, (7, 9, 3)).astype(np.float32)  # negatives and HDR values too
    write_exr(tmp_path / "a.exr", image)
    back = read_exr(tmp_path / "a.exr")
    assert back.dtype == np.float32 and np.array_equal(back, image)


def test_files_mitsuba_writes_read_as_mitsuba_reads_them(tmp_path):
    from scatterlab.render.backend import mitsuba

    mi = mitsuba()
    rgba = np.random.default_rng(4).uniform(0.0, 4.0, (5, 6, 4)).astype(np.float16)
    mi.Bitmap(rgba, mi.Bitmap.PixelFormat.RGBA).write(str(tmp_path / "half.exr"))
    theirs = np.asarray(mi.Bitmap(str(tmp_path / "half.exr")).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.Float32,
                                                                      srgb_gamma=False))
    assert np.array_equal(read_exr(tmp_path / "half.exr"), theirs)  # half → float exactly, alpha dropped
    grey = np.random.default_rng(5).uniform(0.0, 1.0, (4, 3, 1)).astype(np.float32)
    mi.Bitmap(grey, mi.Bitmap.PixelFormat.Y).write(str(tmp_path / "grey.exr"))
    assert np.array_equal(read_exr(tmp_path / "grey.exr"), np.repeat(grey, 3, axis=2))


def test_bad_files_and_arrays_are_clear_errors_and_nothing_is_overwritten(tmp_path):
    (tmp_path / "junk.exr").write_bytes(b"not an exr")
    with pytest.raises(ScatterLabError, match="cannot read EXR"):
        read_exr(tmp_path / "junk.exr")
    with pytest.raises(ScatterLabError, match="no such image"):
        read_exr(tmp_path / "missing.exr")
    with pytest.raises(ScatterLabError, match=r"\(H, W, 3\)"):
        write_exr(tmp_path / "b.exr", np.zeros((4, 4)))
    write_exr(tmp_path / "c.exr", np.ones((2, 2, 3)))
    with pytest.raises(ScatterLabError):
        write_exr(tmp_path / "c.exr", np.zeros((2, 2, 3)))
    assert np.array_equal(read_exr(tmp_path / "c.exr"), np.ones((2, 2, 3), np.float32))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.exr", "junk.exr"]  # no temporary file left


def test_the_size_comes_from_the_header(tmp_path):
    from scatterlab.compare import image_size
    from scatterlab.exr import exr_size

    path = write_exr(tmp_path / "a.exr", np.zeros((5, 7, 3), np.float32))
    assert exr_size(path) == (7, 5) == image_size(path)
    (tmp_path / "bad.exr").write_bytes(b"not an exr")
    with pytest.raises(ScatterLabError, match="cannot read EXR"):
        exr_size(tmp_path / "bad.exr")
