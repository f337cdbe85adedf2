"""Packaging: import cost, what the import pulls in, what the wheel ships."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_is_lazy(tmp_path):
    """``import cgda_gym`` pulls in none of the heavy libraries (what that
    costs in seconds is benchmarks/bench_dtw.py's to measure, not a test's)."""
    code = ("import sys, json; import cgda_gym; "
            "print(json.dumps(sorted(m for m in ('tslearn', 'torch', 'matplotlib', 'numba', "
            "'mujoco', 'stable_baselines3') if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=tmp_path, check=True).stdout
    heavy = json.loads(out)
    assert heavy == [], f"import cgda_gym imported {heavy}"


def test_a_fresh_process_loads_the_kernels_from_the_disk_cache(tmp_path):
    """numba compiles the kernels once per machine: a second process loads
    them from the on-disk cache (hits, no misses) instead of compiling again.
    What that saves in seconds is benchmarks/bench_dtw.py's to measure."""
    code = ("import json, numpy as np, cgda_gym; from cgda_gym.core import _dtw_kernels as k; "
            "x = np.zeros((5, 2)); cgda_gym.discrepancy(x, x); cgda_gym.discrepancy_batch([x], x); "
            "cgda_gym.dtw_cost(x[:, 0], x[:, 0]); "
            "d = [getattr(k, n) for n in dir(k) if hasattr(getattr(k, n), 'stats')]; "
            "print(json.dumps([sum(sum(f.stats.cache_hits.values()) for f in d), "
            "sum(sum(f.stats.cache_misses.values()) for f in d)]))")
    runs = [json.loads(subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path,
                                      capture_output=True, text=True).stdout) for _ in range(2)]
    hits, misses = runs[1]
    assert hits > 0 and misses == 0, f"second process: {hits} cache hits, {misses} misses"


def test_wheel_ships_the_assets(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(tmp_path), str(ROOT)], check=True, capture_output=True)
    wheel = next(tmp_path.glob("cgda_gym-*.whl"))
    names = zipfile.ZipFile(wheel).namelist()
    assets = sorted(p.name for p in (ROOT / "assets").iterdir() if p.suffix in (".xml", ".md"))
    assert assets
    for name in assets:
        assert f"cgda_gym/assets/{name}" in names
    assert "agents/__init__.py" in names and "cgda_gym/core/_dtw_kernels.py" in names
    entry_points = zipfile.ZipFile(wheel).read(
        next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert "cgda = cgda_gym.app.cli:entry" in entry_points
