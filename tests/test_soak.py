"""The soak (benchmarks/soak.py) at a small count: extreme, bang-bang and
random genomes through CGDA-v0 on every built-in action without an
exception or a NaN, and episodes in one process without memory growth.
The full counts (10,000 genomes per action, 10,000 episodes) are the
benchmark's, reported in the README."""

import numpy as np

from benchmarks.soak import extreme_genomes, soak_genomes, soak_memory

#: genomes per action: the 8 extremes and 32 more
GENOMES = 40
#: episodes of the memory soak, and between readings
EPISODES, EVERY = 300, 100
#: growth allowed after the first chunk: far below a leak of a page per episode (4 KiB x 200)
MAX_GROWTH_MIB = 0.5


def test_extremes_are_the_corners_and_edges_of_the_box():
    genomes = extreme_genomes(6, 3, home=np.full(6, 0.25))
    assert [g.tolist() for g in genomes[:6]] == [
        [-1.0] * 6, [1.0] * 6, [-1.0, 1, -1, 1, -1, 1], [1.0, -1, 1, -1, 1, -1],
        [-1.0, -1, 1, 1, -1, -1], [1.0, 1, -1, -1, 1, 1]]
    assert genomes[6].tolist() == [0.0] * 6 and genomes[7].tolist() == [0.25] * 6


def test_every_action_survives_extreme_and_random_genomes():
    report = soak_genomes(GENOMES, seed=0)
    assert [s.action for s in report] == ["move", "rotate", "wax", "paint"]
    for soak in report:
        assert soak.failures == [], (soak.action, soak.failures[:3])
        assert soak.episodes == GENOMES
        assert 0.0 <= soak.d_min <= soak.d_max < np.inf


def test_episodes_in_one_process_keep_memory_flat():
    memory = soak_memory(EPISODES, EVERY)
    assert [n for n, _ in memory.readings] == [0, 100, 200, 300]
    assert memory.growth < MAX_GROWTH_MIB, memory.readings
