import numpy as np
import pytest

from cgda_gym import FeatureTrajectory, Generalization, generalize
from cgda_gym.core.generalization import KERNELS


def demos_of(rng, count=4, n_features=2):
    out = []
    for k in range(count):
        n = int(rng.integers(30, 80))
        times = np.cumsum(rng.uniform(0.05, 0.15, n)) + rng.uniform(0, 100)
        values = rng.normal(size=(n, n_features)) + np.linspace(0, 3, n)[:, None]
        out.append(FeatureTrajectory(times, values, [f"v{i}" for i in range(n_features)],
                                     source=f"demo{k}"))
    return out


def plain_interval_points(demos, k):
    """The rule written with loops: bins of rescaled time, sample at exactly
    i/K in bin i, the last sample (tau = 1) in the last bin."""
    sums = np.zeros((k, demos[0].n_features))
    tsum = np.zeros(k)
    count = np.zeros(k)
    for demo in demos:
        t0, t1 = demo.times[0], demo.times[-1]
        for t, v in zip(demo.times, demo.values):
            tau = (t - t0) / (t1 - t0)
            i = min(int(tau * k), k - 1)
            sums[i] += v
            tsum[i] += tau
            count[i] += 1
    return sums / count[:, None], tsum / count


def test_points_are_interval_averages_of_all_demos():
    rng = np.random.default_rng(0)
    demos = demos_of(rng)
    gen = generalize(demos, n_intervals=7)
    points, times = plain_interval_points(demos, 7)
    np.testing.assert_allclose(gen.points, points, rtol=1e-12)
    np.testing.assert_allclose(gen.times, times, rtol=1e-12)
    assert gen.duration == pytest.approx(np.mean([d.duration for d in demos]))
    assert gen.names == ("v0", "v1") and gen.n_demos == 4


@pytest.mark.parametrize("durations, interval, expected", [
    ([10.0, 12.0], 1.0, 11), ([10.0, 11.0], 1.0, 11), ([2.4, 2.4], 1.0, 2),
    ([0.5, 0.5], 1.0, 2), ([27.0, 27.0], 3.0, 9), ([8.9, 8.9], 3.0, 3)])
def test_number_of_intervals_follows_mean_duration(durations, interval, expected):
    demos = [FeatureTrajectory(np.linspace(0, d, 200), np.linspace(0, 1, 200)) for d in durations]
    assert len(generalize(demos, interval=interval).points) == expected


def test_linear_rbf_interpolates_and_is_piecewise_linear_between_points():
    rng = np.random.default_rng(1)
    gen = generalize(demos_of(rng), n_intervals=9)
    np.testing.assert_allclose(gen.g(gen.times), gen.points, atol=1e-10)
    tau = np.linspace(gen.times[0], gen.times[-1], 301)
    for d in range(gen.n_features):
        np.testing.assert_allclose(gen.g(tau)[:, d], np.interp(tau, gen.times, gen.points[:, d]),
                                   atol=1e-10)


def test_linear_rbf_matches_scipy_rbf_without_polynomial():
    from scipy.interpolate import Rbf  # scipy's legacy Rbf: phi(r) = r, no polynomial term
    rng = np.random.default_rng(2)
    gen = generalize(demos_of(rng, n_features=3), n_intervals=6, extrapolation="rbf")
    tau = np.linspace(0, 1, 97)
    for d in range(3):
        rbf = Rbf(gen.times, gen.points[:, d], function="linear")
        np.testing.assert_allclose(gen.g(tau)[:, d], rbf(tau), atol=1e-9)


def test_clamp_holds_the_end_points_where_the_rbf_runs_away():
    """A constant feature: the paper's formula leaves the constant before the
    first and after the last point; the default holds the end points."""
    demos = [FeatureTrajectory(np.linspace(0, 5, 60), np.full(60, 0.475)) for _ in range(3)]
    clamped = generalize(demos, n_intervals=6)
    literal = generalize(demos, n_intervals=6, extrapolation="rbf")
    tau = np.linspace(0, 1, 101)
    np.testing.assert_allclose(clamped.g(tau), 0.475, atol=1e-12)
    assert np.abs(literal.g([0.0, 1.0]) - 0.475).min() > 0.01
    inside = tau[(tau >= clamped.times[0]) & (tau <= clamped.times[-1])]
    np.testing.assert_allclose(literal.g(inside), clamped.g(inside), atol=1e-12)
    with pytest.raises(ValueError, match="unknown extrapolation"):
        generalize(demos, extrapolation="mirror")


@pytest.mark.parametrize("kernel", KERNELS)
def test_every_kernel_interpolates_the_points(kernel):
    gen = generalize(demos_of(np.random.default_rng(3)), n_intervals=8, kernel=kernel)
    np.testing.assert_allclose(gen.g(gen.times), gen.points, atol=1e-8)


def test_g_shapes_and_domain():
    gen = generalize(demos_of(np.random.default_rng(4)), n_intervals=5)
    assert gen.g(0.5).shape == (1, 2)
    assert gen.g([0, 0.5, 1]).shape == (3, 2)
    with pytest.raises(ValueError, match=r"tau must lie in \[0, 1\].*1.5"):
        gen.g([0.2, 1.5])
    with pytest.raises(ValueError, match="tau must lie"):
        gen.g([np.nan])


def test_sample_and_select():
    gen = generalize(demos_of(np.random.default_rng(5)), n_intervals=5)
    traj = gen.sample(11)
    assert len(traj) == 11 and traj.duration == pytest.approx(gen.duration)
    np.testing.assert_allclose(traj.values, gen.g(np.linspace(0, 1, 11)))
    sub = gen.select(["v1"])
    np.testing.assert_allclose(sub.g(np.linspace(0, 1, 13)), gen.g(np.linspace(0, 1, 13))[:, [1]])
    with pytest.raises(ValueError, match="n must be an integer >= 2"):
        gen.sample(1)


@pytest.mark.parametrize("kernel", ["linear", "cubic"])
def test_save_load_round_trip(tmp_path, kernel):
    gen = generalize(demos_of(np.random.default_rng(6)), n_intervals=6, kernel=kernel,
                     extrapolation="rbf")
    back = Generalization.load(gen.save(tmp_path / "g.npz"))
    assert back.names == gen.names and back.kernel == kernel and back.n_demos == 4
    assert back.extrapolation == "rbf"
    assert back.duration == gen.duration
    tau = np.linspace(0, 1, 50)
    np.testing.assert_array_equal(back.g(tau), gen.g(tau))
    with pytest.raises(ValueError, match="saved as .npz"):
        gen.save(tmp_path / "g.csv")


def test_errors():
    rng = np.random.default_rng(7)
    demos = demos_of(rng)
    with pytest.raises(ValueError, match="at least one demonstration"):
        generalize([])
    with pytest.raises(ValueError, match="n_intervals must be an integer >= 2"):
        generalize(demos, n_intervals=1)
    with pytest.raises(ValueError, match="interval must be a positive"):
        generalize(demos, interval=0)
    with pytest.raises(ValueError, match=r"interval \d+ of 150 holds no sample"):
        generalize(demos, n_intervals=150)   # fewer than the 207 samples, but unevenly spread
    with pytest.raises(ValueError, match=r"500 intervals for 207 samples in all"):
        generalize(demos, n_intervals=500)
    with pytest.raises(ValueError, match=r"e\+300 intervals for 207 samples in all"):
        generalize(demos, interval=1e-300)
    other = FeatureTrajectory([0, 1, 2], np.zeros((3, 2)), ["a", "b"], source="odd.csv")
    with pytest.raises(ValueError, match=r"demos\[1\] \(odd.csv\) has features \('a', 'b'\)"):
        generalize([demos[0], other])
    with pytest.raises(ValueError, match="unknown kernel"):
        generalize(demos, kernel="gaussian")


def test_generalize_records_the_demonstrations_spread_as_a_yardstick(tmp_path):
    from cgda_gym import discrepancy
    rng = np.random.default_rng(5)
    demos = [FeatureTrajectory(np.linspace(0, 3 + k, 40), rng.normal(size=(40, 3)).cumsum(axis=0),
                               ["x", "y", "z"]) for k in range(4)]
    gen = generalize(demos)
    assert gen.demo_discrepancies.shape == (4, 3)
    for demo, row in zip(demos, gen.demo_discrepancies):
        np.testing.assert_allclose(row, discrepancy(demo, gen, per_feature=True)[1], rtol=1e-12)
    assert gen.yardstick() == pytest.approx(np.median([discrepancy(d, gen) for d in demos]))
    sub = gen.select(["z", "x"])
    assert sub.yardstick() == pytest.approx(np.median(gen.demo_discrepancies[:, [2, 0]].sum(axis=1)))
    back = Generalization.load(gen.save(tmp_path / "g.npz"))
    np.testing.assert_array_equal(back.demo_discrepancies, gen.demo_discrepancies)
    assert Generalization(gen.points, gen.times, gen.duration, gen.names).yardstick() is None


def test_anchored_ends_start_and_end_where_the_demonstrations_do():
    """anchor_ends adds the demonstrations' mean first and last frames at tau
    0 and 1 to the paper's interval averages (which it keeps); the paper's
    clamped form holds the first interval's average instead."""
    rng = np.random.default_rng(3)
    demos = []
    for k in range(4):
        t = np.linspace(0, 5 + 0.2 * k, 60)
        values = np.column_stack([t ** 2 + rng.normal(0, 0.1, 60), np.sin(t) + 0.05 * k])
        demos.append(FeatureTrajectory(t, values, ["x", "y"]))
    plain = generalize(demos)
    anchored = generalize(demos, anchor_ends=True)
    first = np.mean([d.values[0] for d in demos], axis=0)
    last = np.mean([d.values[-1] for d in demos], axis=0)
    np.testing.assert_allclose(anchored.g(0.0)[0], first, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(anchored.g(1.0)[0], last, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(anchored.points[1:-1], plain.points, rtol=1e-12)
    np.testing.assert_allclose(anchored.times[1:-1], plain.times, rtol=1e-12)
    np.testing.assert_allclose(plain.g(0.0)[0], plain.points[0])  # clamped: the first average
    assert abs(plain.g(0.0)[0, 0] - first[0]) > 0.1
    inside = np.linspace(anchored.times[1], anchored.times[-2], 50)
    np.testing.assert_allclose(anchored.g(inside), plain.g(inside), rtol=1e-9, atol=1e-12)


def test_cgda_generalize_anchors_the_ends_when_asked(tmp_path):
    from cgda_gym.app.cli import main

    for k in range(3):
        t = np.linspace(0, 4, 40)
        FeatureTrajectory(t, np.column_stack([t + 0.1 * k, 0 * t]), ["x", "y"]).save(tmp_path / f"d{k}.csv")
    files = [str(tmp_path / f"d{k}.csv") for k in range(3)]
    assert main(["generalize", *files, "-o", str(tmp_path / "plain.npz")]) == 0
    assert main(["generalize", *files, "--anchor-ends", "-o", str(tmp_path / "anchored.npz")]) == 0
    plain, anchored = (Generalization.load(tmp_path / f"{n}.npz") for n in ("plain", "anchored"))
    assert anchored.g(0.0)[0, 0] == pytest.approx(0.1) and plain.g(0.0)[0, 0] > 0.2
    assert len(anchored.points) == len(plain.points) + 2


def test_a_sample_is_a_named_trajectory_of_f_over_the_duration():
    rng = np.random.default_rng(3)
    demos = [FeatureTrajectory(np.linspace(0, 4, 30), rng.normal(size=(30, 2)), ["a", "b"]) for _ in range(3)]
    gen = generalize(demos, n_intervals=5)
    sample = gen.sample(7)
    np.testing.assert_allclose(sample.times, np.linspace(0, 1, 7) * gen.duration)
    np.testing.assert_allclose(sample.values, gen.g(np.linspace(0, 1, 7)))
    assert sample.names == ("a", "b") and sample.source == "generalization"


def test_generalize_passes_on_its_kernel_and_count_and_takes_one_trajectory():
    """The spread is computed with the kernel asked for (its D against the
    cubic f, not the linear one), n_demos counts the demonstrations, one
    FeatureTrajectory is one demonstration; a frame's duration is enough."""
    from cgda_gym.core.dtw import discrepancy
    from cgda_gym.core.generalization import MIN_DURATION_S

    rng = np.random.default_rng(5)
    demos = [FeatureTrajectory(np.linspace(0, 3, 25), np.sin(np.linspace(0, 3, 25))[:, None]
                               + rng.normal(0, 0.05, (25, 1)), ["a"]) for _ in range(3)]
    cubic = generalize(demos, n_intervals=6, kernel="cubic")
    assert cubic.kernel == "cubic" and cubic.n_demos == 3
    np.testing.assert_allclose(cubic.demo_discrepancies[:, 0], [discrepancy(d, cubic) for d in demos])
    one = generalize(demos[0], n_intervals=6)
    np.testing.assert_array_equal(one.points, generalize([demos[0]], n_intervals=6).points)
    short = FeatureTrajectory([0.0, MIN_DURATION_S], [[0.0], [1.0]], ["a"])
    assert generalize(short, n_intervals=2).n_demos == 1


def test_as_many_intervals_as_samples_is_allowed_and_an_empty_one_is_named():
    from cgda_gym.core.generalization import interval_averages

    demo = FeatureTrajectory(np.arange(4.0), np.arange(4.0)[:, None], ["a"])
    points, times = interval_averages([demo], 4)             # one sample in each
    np.testing.assert_allclose(points[:, 0], [0, 1, 2, 3])
    np.testing.assert_allclose(times, [0, 1 / 3, 2 / 3, 1])
    gappy = FeatureTrajectory([0.0, 0.1, 0.2, 3.0], np.zeros((4, 1)), ["a"])
    with pytest.raises(ValueError) as info:
        interval_averages([gappy], 3)
    assert str(info.value) == ("interval 1 of 3 holds no sample of any demonstration; the demonstrations have 4 "
                               "samples at the fewest: ask for fewer intervals")
