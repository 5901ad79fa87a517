"""Movies (`warpsph render --movie`): .gif and .mp4 read back with imageio (frame count, size,
frame rate), one colour range and one view over all frames."""

import numpy as np
import pytest
from helpers import small_tank_run

from warpsph import FLUID, RunFile
from warpsph.cli import main
from warpsph.post import movie, render

iio = pytest.importorskip("imageio.v3")


@pytest.fixture(scope="module")
def tank_2d(tmp_path_factory):
    return small_tank_run(tmp_path_factory.mktemp("movie2d"), 2)


def test_gif_and_mp4_of_two_frames(tank_2d, tmp_path, capsys):
    """Two frames each: the .gif has the rendered pictures' size and 1/fps frame delays; the
    .mp4 the same pictures padded to whole 16 px blocks, at fps."""
    from PIL import Image

    [picture] = render(tank_2d, "pressure", [0.0], tmp_path)
    height, width = np.asarray(Image.open(picture)).shape[:2]
    argv = ["render", str(tank_2d), "--times", "0", "0.02", "--fps", "5"]
    assert main([*argv, "--movie", str(tmp_path / "tank.gif")]) == 0
    assert "5 frames/s: 0.05 x real time" in capsys.readouterr().out
    frames = iio.imread(tmp_path / "tank.gif", index=None)
    assert frames.shape == (2, height, width, 3)
    assert iio.immeta(tmp_path / "tank.gif", index=0)["duration"] == 200  # [ms] = 1/fps
    assert not np.array_equal(frames[0], frames[1])  # (the time label differs)
    mp4 = movie(tank_2d, tmp_path / "tank.mp4", "velocity", [0.0, 0.02], fps=12.5)
    import imageio

    reader = imageio.v2.get_reader(mp4)
    assert reader.count_frames() == 2
    meta = reader.get_meta_data()
    assert meta["fps"] == pytest.approx(12.5)
    assert meta["size"] == (width + (-width) % 16, height + (-height) % 16)
    assert not list(tmp_path.glob(".*partial*"))  # written through a renamed temporary file


def test_one_colour_range_and_view_for_every_frame(tank_2d, tmp_path, monkeypatch):
    """Every frame is drawn with the same colour range, the 1st..99th percentile of the fluid
    over all the movie's frames, and the same window, the box of all frames' particles."""
    import warpsph.post as post

    calls = []
    original = post._render_frame

    def record(file, dim, data, value, label, t, limits, dx, window=None, outline=None):
        calls.append((tuple(limits), tuple(window)))
        original(file, dim, data, value, label, t, limits, dx, window, outline)

    monkeypatch.setattr(post, "_render_frame", record)
    movie(tank_2d, tmp_path / "all.gif")
    run = RunFile(tank_2d)
    assert len(calls) == len(run.times) and len(set(calls)) == 1
    pooled = np.concatenate(
        [f["p"][f["body"] == FLUID] for f in (fr.fields() for fr in run.frames())]
    )
    assert calls[0][0] == pytest.approx(tuple(np.percentile(pooled, [1, 99])))
    calls.clear()
    movie(tank_2d, tmp_path / "fixed.gif", limits=(0, 5000), window=(0, 0.5, 0, 0.6))
    assert set(calls) == {((0, 5000), (0, 0.5, 0, 0.6))}


def test_movie_errors(tank_2d, tmp_path):
    with pytest.raises(ValueError, match=r"--movie=.*\.avi: allowed a file name ending in .mp4"):
        movie(tank_2d, tmp_path / "tank.avi")
    with pytest.raises(ValueError, match=r"--fps=60: allowed a number in \(0, 50\] for a .gif"):
        movie(tank_2d, tmp_path / "tank.gif", fps=60)
    with pytest.raises(ValueError, match=r"--range=2 1: allowed MIN MAX, MIN < MAX"):
        movie(tank_2d, tmp_path / "tank.mp4", limits=(2, 1))
    assert main(["render", str(tank_2d), "--fps", "10"]) == 2  # --fps without --movie


def test_3d_movie(tmp_path):
    """A 3D tank: a two-frame .mp4 of 1200 x 800 px (the 3D pictures' size, 16 px blocks)."""
    import imageio

    path = small_tank_run(tmp_path, 3)
    out = movie(path, tmp_path / "tank3d.mp4", times=[0.0, 0.02])
    reader = imageio.v2.get_reader(out)
    assert reader.count_frames() == 2 and reader.get_meta_data()["size"] == (1200, 800)
