"""The figures of cgda_gym.app.plotting (Figs. 4 and 5 of an execution)."""

import numpy as np

from cgda_gym.core.feature_space import UNITS
import pytest

from cgda_gym.app.plotting import path_plane, plot_convergence, plot_features

PNG = b"\x89PNG\r\n\x1a\n"
HISTORY = [(10, 5.0), (20, 3.2), (40, 3.2), (60, 1.1), (100, 0.4)]


def test_convergence_writes_a_png_and_closes_it(tmp_path):
    import matplotlib.pyplot as plt
    path = tmp_path / "convergence.png"
    fig = plot_convergence(HISTORY, path, human=0.8, title="wax: ga, seed 0")
    assert path.read_bytes().startswith(PNG) and path.stat().st_size > 5000
    assert not plt.fignum_exists(fig.number)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_title()) == (
        "evaluations", "best discrepancy D", "wax: ga, seed 0")
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["held-out human repetition"]
    dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert len(dashed) == 1 and dashed[0].get_ydata()[0] == 0.8


def test_convergence_is_drawn_to_the_last_evaluation():
    import matplotlib.pyplot as plt
    fig = plot_convergence(HISTORY, last=5000)
    (curve,) = fig.axes[0].get_lines()
    assert curve.get_xdata()[-1] == 5000 and curve.get_ydata()[-1] == HISTORY[-1][1]
    assert len(curve.get_xdata()) == len(HISTORY) + 1
    plt.close(fig)


def test_convergence_without_human_has_no_legend():
    import matplotlib.pyplot as plt
    fig = plot_convergence(np.array(HISTORY))
    assert fig.axes[0].get_legend() is None and len(fig.axes[0].get_lines()) == 1
    assert plt.fignum_exists(fig.number)  # not saved: left open for the caller
    plt.close(fig)
    with pytest.raises(ValueError, match="history must be"):
        plot_convergence([])


def test_features_one_panel_per_feature(tmp_path):
    import matplotlib.pyplot as plt
    names = ["x", "y", "z", "area"]
    ref_t = np.linspace(0, 8, 50)
    ref = np.column_stack([np.sin(ref_t + k) for k in range(4)])
    exe_t = np.linspace(0, 8, 30)
    exe = np.column_stack([np.sin(exe_t + k) + 0.1 for k in range(4)])
    path = tmp_path / "features.png"
    fig = plot_features(ref_t, ref, exe_t, exe, names, path, title="wax: D = 0.4")
    assert path.read_bytes().startswith(PNG) and path.stat().st_size > 5000
    assert not plt.fignum_exists(fig.number)
    assert len(fig.axes) == len(names)
    # each axis carries its feature's unit
    assert [ax.get_ylabel() for ax in fig.axes] == [f"{n} [{UNITS[n]}]" if UNITS[n] != "1" else n
                                                     for n in names]
    assert fig.axes[-1].get_xlabel() == "time [s]"
    assert fig.get_suptitle() == "wax: D = 0.4"
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == [
        "reference (generalization)", "executed (camera)"]
    grey, red = fig.axes[2].get_lines()
    np.testing.assert_array_equal(grey.get_ydata(), ref[:, 2])
    np.testing.assert_array_equal(red.get_xdata(), exe_t)
    assert grey.get_color() == "0.4" and red.get_color() == "C3"
    limits = {ax.get_xlim() for ax in fig.axes}
    assert len(limits) == 1  # shared x


def test_features_with_the_human_and_the_path_in_a_plane(tmp_path):
    """WAX-like: the path panel draws y against z for the reference, the
    execution and the human repetition; path_plane picks the plane of the
    reference's two widest spatial features."""
    import matplotlib.pyplot as plt
    names = ["x", "y", "z"]
    t = np.linspace(0, 6, 61)
    phi = 2 * np.pi * t / 6
    ref = np.column_stack([0.44 + 0.001 * t, np.cos(phi) * 0.15, np.sin(phi) * 0.15])
    assert path_plane(ref, names, names) == ("y", "z")
    assert path_plane(ref, names, ["angle"]) is None and path_plane(ref[:, :1], ["x"], ["x"]) is None
    fig = plot_features(t, ref, t, ref * 1.1, names, tmp_path / "f.png", human=(t, ref * 0.9),
                        plane=("y", "z"))
    assert len(fig.axes) == 4 and fig.axes[3].get_xlabel() == "y [m]" and fig.axes[3].get_ylabel() == "z [m]"
    lines = [l for l in fig.axes[3].get_lines() if len(l.get_xdata()) > 1]
    np.testing.assert_allclose(lines[0].get_xdata(), ref[:, 1])
    np.testing.assert_allclose(lines[2].get_ydata(), ref[:, 2] * 0.9)
    assert len(fig.axes[0].get_lines()) == 3 and not plt.fignum_exists(fig.number)
    with pytest.raises(ValueError, match="plane must be two different names"):
        plot_features(t, ref, t, ref, names, plane=("y", "angle"))
    with pytest.raises(ValueError, match=r"human: times \(61,\) and values \(61, 2\)"):
        plot_features(t, ref, t, ref, names, human=(t, ref[:, :2]))


def test_features_checks_shapes():
    with pytest.raises(ValueError, match=r"executed: times \(3,\) and values \(3, 1\)"):
        plot_features([0, 1], [[0, 1], [1, 2]], [0, 1, 2], [0, 1, 2], ["x", "y"])
    import matplotlib.pyplot as plt
    fig = plot_features([0, 1], [0, 1], [0, 1, 2], [0, 1, 2], ["x"])
    assert len(fig.axes) == 1
    plt.close(fig)
