"""The record of a run's inputs: what run.json keeps under ``inputs`` (the
action as given, the sha256 of its reference, of its held-out repetition and
of the world it executes in, the folder's copy of an action given as a file
and the sha256 of every file of that copy), and the checks that a run goes on
only on the inputs it began with (:func:`recorded_spec`, :func:`changed_inputs`).
"""

from __future__ import annotations

import hashlib
import os
import shutil
from pathlib import Path

from ..validation import parse_document
from .config import INPUTS, ConfigError, RunConfig
from .naming import named
from .run_files import COPIES, SETTINGS, settings_text

__all__ = ["spec_of", "copy_inputs", "recorded_inputs", "changed_inputs", "recorded_spec",
           "world_fingerprint"]


def spec_of(config: RunConfig):
    """The action's spec as this command names it (ConfigError-like messages
    from the spec loader pass through)."""
    from ..task.registry import get_action

    return get_action(config.action)


def _digest(value) -> str | None:
    """The sha256 of a file's bytes, or of a loaded reference or trajectory."""
    from ..core.generalization import Generalization
    from ..core.io import fingerprint

    if value is None:
        return None
    if isinstance(value, (str, os.PathLike)):
        from .outputs import file_sha256

        return file_sha256(value)
    if isinstance(value, Generalization):
        return fingerprint(value)
    digest = hashlib.sha256()  # a FeatureTrajectory
    for part in (value.times, value.values, "\0".join(value.names).encode("utf-8")):
        digest.update(part if isinstance(part, bytes) else part.astype("<f8").tobytes())
    return digest.hexdigest()


def _digests(config: RunConfig, spec) -> dict:
    return {"reference_sha256": _digest(spec.reference), "held_out_sha256": _digest(spec.held_out),
            "world_sha256": world_fingerprint(config, spec)}


def world_fingerprint(config: RunConfig, spec) -> str:
    """The sha256 of the scene a run executes in: its variant's, and with a
    robot file's robot, that robot's too."""
    from ..world.scene import robot_of

    variant = _variant_of(config, spec)
    robot = robot_of(variant, config.env.get("robot", spec.robot))
    if not robot.composed:
        return variant.fingerprint   # cgda's own robots (the variant names the scene): as 0.9 to 0.11
    return hashlib.sha256((variant.fingerprint + robot.fingerprint).encode("ascii")).hexdigest()


def _variant_of(config: RunConfig, spec):
    """The scene variant the run executes in (its --variant, else its action's)."""
    from ..world.variants import get_variant

    return get_variant(config.env.get("variant", spec.variant))


#: variants whose world changed since run.json began recording it (cgda-gym 0.9): a run
#: of an older version in one of them does not resume
_WORLD_CHANGED = ("blocked",)


def copy_inputs(config: RunConfig, spec, out: Path) -> dict:
    """Copy the action's spec (with its reference and held-out repetition)
    into ``out/inputs/`` when it came from a file; what run.json records."""
    inputs = {"action": config.action, **_digests(config, spec)}
    given = Path(config.action)
    if given.suffix in (".toml", ".json", ".npz") and given.is_file():
        inputs["action_path"] = os.fspath(given.resolve())
        folder = out / INPUTS
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir()
        if given.suffix == ".npz":
            shutil.copyfile(given, folder / given.name)
            inputs["copy"] = f"{INPUTS}/{given.name}"
        else:
            copy = spec.with_options(demonstrator=None).save(folder / f"{spec.name}{given.suffix}")
            inputs["copy"] = f"{INPUTS}/{copy.name}"
        # every file of the copy (the spec and what it names), so that --resume refuses an edited one
        inputs[COPIES] = {p.name: _digest(p) for p in sorted(folder.iterdir()) if p.is_file()}
    return inputs


def _check_copies(out: Path, recorded: dict) -> None:
    """ConfigError naming the file unless every copy in ``out/inputs/`` that
    run.json records is there with the bytes it had (a run.json of an older
    version records none: nothing to check)."""
    copies = recorded.get(COPIES)
    if copies is None:
        return
    if not isinstance(copies, dict):
        raise named(ConfigError, lambda say: f"{out / SETTINGS}: inputs.{COPIES} must be an object of file "
                    f"names and sha256 digests, got {copies!r}: start the run again with "
                    f"{say('overwrite', True)}")
    for name, digest in copies.items():
        path = out / INPUTS / name
        if Path(name).name != name or not path.is_file():
            raise named(ConfigError, lambda say: f"{path}: the copy of the run's input that {SETTINGS} "
                        f"records is missing: start the run again with {say('overwrite', True)}")
        if _digest(path) != digest:
            raise named(ConfigError, lambda say: f"{path}: edited since the run copied it (its sha256 is "
                        f"not the one {SETTINGS} records): the run continues only on the inputs it began "
                        f"with; put the copy back, or start the run again with {say('overwrite', True)}")


def recorded_inputs(out: Path) -> dict | None:
    """run.json's record of the inputs of the run in ``out`` (None: it records none)."""
    try:
        raw = parse_document(settings_text(out / SETTINGS), str(out / SETTINGS))
    except ValueError:
        return None
    inputs = raw.get(INPUTS) if isinstance(raw, dict) else None
    return inputs if isinstance(inputs, dict) else None


def changed_inputs(config: RunConfig, spec, recorded: dict | None) -> str | None:
    """What changed in the inputs (as ``spec`` has them now) since a run
    recorded them (``recorded``: :func:`recorded_inputs`); None if nothing
    did (or the run recorded none)."""
    if recorded is None:
        return None
    now = _digests(config, spec)
    variant = _variant_of(config, spec).name
    if "world_sha256" not in recorded and variant not in _WORLD_CHANGED:
        now.pop("world_sha256")   # run.json of an older version records no world: nothing to check
    changed = [key.removesuffix("_sha256").replace("_", "-") for key in now
               if recorded.get(key) != now[key]]
    if not changed:
        return None
    # what each input is, for the message: a file's path, the scene's variant
    where = {name: f" {os.fspath(value)}" if isinstance(value, (str, os.PathLike)) else ""
             for name, value in (("reference", spec.reference), ("held-out", spec.held_out))}
    robot = config.env.get("robot", spec.robot)
    where["world"] = f" ({variant} scene{f', robot {robot}' if robot not in (None, 'teo') else ''})"
    return " and ".join(f"the {name}{where[name]} changed (its sha256 is not the one run.json records)"
                        for name in changed)


def recorded_spec(config: RunConfig, out: Path):
    """The spec of the run in ``out``, from the folder's own copy when it
    made one (a spec file, a saved generalization), else by name."""
    from ..task.registry import get_action

    recorded = recorded_inputs(out)
    copy = (recorded or {}).get("copy")
    if not isinstance(copy, str):
        spec = get_action(config.action)
        # the same action (another name: the checkpoint's check says which) whose reference or
        # scene changed under the run (another version of cgda-gym)
        changed = changed_inputs(config, spec, recorded) \
            if (recorded or {}).get("action") == config.action else None
        if changed:
            raise named(ConfigError, lambda say: f"{out}: since the run began, {changed}: the run "
                        f"continues only in the world it began in; start it again with {say('overwrite', True)}")
        return spec
    path = out / copy
    if not path.is_file() or Path(copy).parts[0] != INPUTS or ".." in Path(copy).parts:
        raise named(ConfigError, lambda say: f"{out}: run.json names the copy {copy!r} of its action, "
                    f"which is not in {out / INPUTS}: start the run again with {say('overwrite', True)}")
    _check_copies(out, recorded)
    spec = get_action(path)
    changed = changed_inputs(config, spec, recorded)
    if changed:
        raise named(ConfigError, lambda say: f"{out}: in the folder's copy of its inputs, {changed}: "
                    f"start the run again with {say('overwrite', True)}")
    return spec
