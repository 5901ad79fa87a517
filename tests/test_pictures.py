"""The pictures' layout (issue 17): a 2D snapshot's colour bar as tall as its axes and no tick
label clipped or under the bar; a 3D picture with visible walls, axes and nothing cut at its
edges; force plots with forces and torques on two axes with their own units."""

import numpy as np
import pytest
from helpers import small_tank_run
from PIL import Image

from warpsph.post import plot, render


@pytest.fixture(scope="module")
def tank_2d(tmp_path_factory):
    return small_tank_run(tmp_path_factory.mktemp("pictures2d"), 2)


@pytest.fixture(scope="module")
def tank_3d(tmp_path_factory):
    return small_tank_run(tmp_path_factory.mktemp("pictures3d"), 3)


@pytest.fixture
def saved_figures(monkeypatch):
    """The matplotlib figures saved while the test runs."""
    from matplotlib.figure import Figure

    figures = []
    original = Figure.savefig

    def savefig(self, *args, **kwargs):
        figures.append(self)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return figures


def _drawn(figure):
    """The renderer of ``figure`` drawn again on an Agg canvas (closing it detached it)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    return canvas.get_renderer()


@pytest.mark.parametrize("window", [None, (-0.03, 1.25, -0.03, 0.2), (0.0, 0.3, -0.05, 0.6)])
def test_2d_colour_bar_matches_the_axes_and_no_label_is_cut(
    tank_2d, tmp_path, saved_figures, window
):
    """The colour bar spans the axes' height within 2 px, in a wide, a tall and the default
    view; every tick label lies inside the picture and clear of the other axes."""
    [picture] = render(tank_2d, "pressure", [0.02], tmp_path, window=window)
    [figure] = saved_figures
    ax, bar = figure.axes
    renderer = _drawn(figure)
    box, bar_box = ax.get_window_extent(renderer), bar.get_window_extent(renderer)
    assert abs(bar_box.height - box.height) < 2.0 and abs(bar_box.y0 - box.y0) < 2.0
    assert bar_box.x0 > box.x1  # beside the axes, not over them
    page = figure.bbox
    for axes, other in ((ax, bar_box), (bar, box)):
        (x0, x1), (y0, y1) = sorted(axes.get_xlim()), sorted(axes.get_ylim())
        shown = [  # the tick labels drawn: those of ticks within the view
            t for t in axes.get_xticklabels() if t.get_text() and x0 <= t.get_position()[0] <= x1
        ] + [t for t in axes.get_yticklabels() if t.get_text() and y0 <= t.get_position()[1] <= y1]
        assert shown
        for label in shown:
            extent = label.get_window_extent(renderer)
            assert page.x0 <= extent.x0 and extent.x1 <= page.x1, label.get_text()
            assert page.y0 <= extent.y0 and extent.y1 <= page.y1, label.get_text()
            assert not extent.overlaps(other), label.get_text()
    for text in (ax.xaxis.label, ax.yaxis.label, ax.title, bar.yaxis.label):
        extent = text.get_window_extent(renderer)
        assert page.x0 <= extent.x0 and extent.x1 <= page.x1 and extent.y1 <= page.y1
    image = np.asarray(Image.open(picture).convert("RGB"))
    assert np.abs(np.subtract(image.shape[:2], (page.height, page.width))).max() <= 1.0


def test_3d_picture_shows_walls_axes_and_cuts_nothing(tank_3d, tmp_path):
    """The walls draw grey over a clear share of the picture, the axes and labels draw black,
    the time label sits at the top left, and the picture's outer 4 px are background (nothing
    is cut at an edge)."""
    [picture] = render(tank_3d, "pressure", [0.02], tmp_path)
    image = np.asarray(Image.open(picture).convert("RGB")).astype(int)
    assert image.shape[:2] == (800, 1200)
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    grey = (np.abs(r - g) < 6) & (np.abs(g - b) < 6) & (r > 90) & (r < 235)
    assert grey.mean() > 0.08  # the translucent tank walls
    black = (r < 60) & (g < 60) & (b < 60)
    assert black.sum() > 3000  # axis lines, ticks and labels, the time, the bar's labels
    assert black[:60, :260].sum() > 100  # "t = 0.020 s"
    border = np.ones(image.shape[:2], bool)
    border[4:-4, 4:-4] = False
    assert (image[border] > 245).all()


@pytest.mark.parametrize(
    "dim, force_unit, torque_unit",
    [(3, "force [N]", "torque [N m]"), (2, "force per unit depth [N/m]", "[N m/m]")],
)
def test_force_plot_has_force_and_torque_axes(
    tank_2d, tank_3d, tmp_path, saved_figures, dim, force_unit, torque_unit
):
    """Forces and torques on two axes, each labelled with its unit, sharing the time axis;
    a probe's plot keeps one axis."""
    path = tank_3d if dim == 3 else tank_2d
    [force_plot, probe_plot] = plot(path, ["tank", "p_half"], tmp_path)
    assert force_plot.name == "hydrostatic_tank_tank.png"
    forces, torques = saved_figures[0].axes
    assert forces.get_ylabel() == force_unit and torque_unit in torques.get_ylabel()
    expected = ["Fx", "Fy", "Fz"][:dim]
    assert [line.get_label() for line in forces.get_lines()] == expected
    assert [line.get_label() for line in torques.get_lines()] == (
        ["Mx", "My", "Mz"] if dim == 3 else ["Mz"]
    )
    assert torques.get_xlabel() == "t [s]" and forces.get_shared_x_axes().joined(forces, torques)
    # the weight of the water sets the force axis, not the torques' scale
    weight = 1000.0 * 9.81 * 0.5 * 0.5 * (0.5 if dim == 3 else 1.0)
    low, high = forces.get_ylim()
    assert high - low < 3.0 * weight
    [probe_axes] = saved_figures[1].axes
    assert probe_axes.get_ylabel() == "pressure [Pa]"
