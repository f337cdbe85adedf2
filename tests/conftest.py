import os

import pytest

from cgda_gym.datasets import find_xgnitive


@pytest.fixture(scope="session")
def xgnitive_root():
    """The real demonstrations; in CI (where ../shared exists) their absence fails."""
    try:
        return find_xgnitive()
    except FileNotFoundError as err:
        if os.environ.get("CI"):
            raise
        pytest.skip(str(err))
