"""The figures of cgda_gym.app.plotting (Figs. 4 and 5 of an execution)."""

import numpy as np
import pytest

from cgda_gym.app.plotting import plot_convergence, plot_features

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
    assert [ax.get_ylabel() for ax in fig.axes] == names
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


def test_features_checks_shapes():
    with pytest.raises(ValueError, match=r"executed: times \(3,\) and values \(3, 1\)"):
        plot_features([0, 1], [[0, 1], [1, 2]], [0, 1, 2], [0, 1, 2], ["x", "y"])
    import matplotlib.pyplot as plt
    fig = plot_features([0, 1], [0, 1], [0, 1, 2], [0, 1, 2], ["x"])
    assert len(fig.axes) == 1
    plt.close(fig)
