"""The numerics (load, generalize, recognize, leave-one-out) need no simulator:
they run in a Python where ``import mujoco`` fails."""

import json
import subprocess
import sys
import textwrap

SCRIPT = textwrap.dedent("""
    import importlib.abc, json, sys

    class NoMujoco(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "mujoco" or name.startswith("mujoco."):
                raise ImportError(f"{name} is blocked in this test")
            return None

    sys.meta_path.insert(0, NoMujoco())
    try:
        import mujoco  # noqa: F401
    except ImportError:
        pass
    else:
        raise SystemExit("the blocker did not block mujoco")

    import cgda_gym
    from cgda_gym import generalize, leave_one_out, recognize
    from cgda_gym.core import io
    from cgda_gym.core.datasets import XGNITIVE_INTERVALS, load_xgnitive

    root = sys.argv[1]
    arm = {a: load_xgnitive(a, "teo/rightArm", root) for a in ("iron", "paint")}
    refs = {a: generalize(d[:-1], interval=XGNITIVE_INTERVALS[a]) for a, d in arm.items()}
    labels = {a: recognize(d[-1], refs, features=["x", "y", "z"])[0] for a, d in arm.items()}
    table = leave_one_out(arm, features=["x", "y", "z"], interval=XGNITIVE_INTERVALS)
    print(json.dumps({
        "sizes": [len(d) for d in arm["iron"]],
        "labels": labels,
        "correct": int(table.correct.sum()), "rows": len(table.correct),
        "fingerprint": io.fingerprint(refs["iron"]),
        "mujoco_loaded": any(m == "mujoco" or m.startswith("mujoco.") for m in sys.modules),
    }))
""")


def test_numerics_run_without_mujoco(xgnitive_root):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(xgnitive_root)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout.strip().splitlines()[-1])
    assert result["sizes"] == [189, 173, 96, 72]
    assert result["labels"] == {"iron": "iron", "paint": "paint"}
    assert (result["correct"], result["rows"]) == (8, 8)
    assert len(result["fingerprint"]) == 64
    assert not result["mujoco_loaded"]
