import os

os.environ.setdefault("MUJOCO_GL", "egl")  # the OpenGL backend and rendering, headless

import pytest  # noqa: E402

from cgda_gym.core.datasets import find_xgnitive  # noqa: E402


@pytest.fixture(scope="session")
def xgnitive_root():
    """The real demonstrations; in CI (where ../shared exists) their absence fails."""
    try:
        return find_xgnitive()
    except FileNotFoundError as err:
        if os.environ.get("CI"):
            raise
        pytest.skip(str(err))


@pytest.fixture(scope="module")
def model():
    """A fresh model of the scene (fresh: painting changes it)."""
    from poses import load_model
    return load_model()


@pytest.fixture
def data(model):
    """The scene's data at the `home` keyframe."""
    import mujoco
    from poses import to_home
    d = mujoco.MjData(model)
    to_home(model, d)
    return d
