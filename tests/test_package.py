"""Packaging: import cost, what the import pulls in, what the wheel ships."""

import json
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_is_cheap_and_lazy(tmp_path):
    code = ("import sys, time, json; t = time.perf_counter(); import cgda_gym; "
            "dt = time.perf_counter() - t; "
            "print(json.dumps([dt, sorted(m for m in ('tslearn', 'torch', 'matplotlib', 'numba', "
            "'mujoco', 'stable_baselines3') if m in sys.modules)]))")
    best = None
    for _ in range(3):  # the best of three: the machine is shared
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             cwd=tmp_path, check=True).stdout
        seconds, heavy = json.loads(out)
        assert heavy == [], f"import cgda_gym imported {heavy}"
        best = seconds if best is None else min(best, seconds)
    assert best < 1.0


def test_first_discrepancy_in_a_fresh_process_uses_the_cache(tmp_path):
    code = ("import time, numpy as np, cgda_gym; x = np.zeros((5, 2)); "
            "cgda_gym.discrepancy(x, x); t = time.perf_counter(); cgda_gym.discrepancy_batch([x], x); "
            "cgda_gym.dtw_cost(x[:, 0], x[:, 0]); t0 = time.perf_counter(); "
            "cgda_gym.discrepancy(x, x); print(time.perf_counter() - t0)")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, capture_output=True)
    # second process: kernels come from numba's on-disk cache
    import time
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, cwd=tmp_path, capture_output=True)
    assert time.perf_counter() - start < 10.0  # generous: compiling all three takes longer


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
    assert "cgda = cgda_gym.app.cli:main" in entry_points
