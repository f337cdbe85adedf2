"""Where the package's data files are, installed or in a source checkout.

The MJCF model files live in the repository's top-level ``assets/`` folder. A
wheel installs them as ``cgda_gym/assets`` (see pyproject.toml); a source
checkout or an editable install uses the repository's folder itself.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["asset_path", "ASSETS"]

_HERE = Path(__file__).resolve().parent


def _assets_folder() -> Path:
    for folder in (_HERE / "assets", _HERE.parent / "assets"):
        if folder.is_dir():
            return folder
    raise FileNotFoundError(f"the model files were not found in {_HERE / 'assets'} or "
                            f"{_HERE.parent / 'assets'}; reinstall cgda-gym (pip install .)")


ASSETS = _assets_folder()


def asset_path(name: str = "") -> Path:
    """The path of a file in the assets folder (the folder itself for "")."""
    path = ASSETS / name
    if not path.exists():
        raise FileNotFoundError(f"no asset {name!r} in {ASSETS}; it holds "
                                f"{sorted(p.name for p in ASSETS.iterdir())}")
    return path
