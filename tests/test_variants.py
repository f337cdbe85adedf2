"""Scene variants (cgda_gym.world.variants): the world changes, the reference
does not; the blocked scene's box is in the replayed arm's way and off the
object's path; the shifted start starts elsewhere, the object in the hand."""

import dataclasses

import mujoco
import numpy as np
import pytest

import cgda_gym
from cgda_gym.task.env import CGDAEnv
from cgda_gym.task.evaluation import GenomeSpace, rollout
from cgda_gym.task.imitation import imitate
from cgda_gym.world.variants import BLOCK, VARIANTS, get_variant, obstacle_geoms


def box_distance(point, box):
    """A point's distance from an axis-aligned box (0 inside), in plain numpy."""
    gap = np.maximum(np.abs(np.asarray(point) - box.position) - box.half_size, 0.0)
    return float(np.linalg.norm(gap))


def contacts_with(env, genome, geoms):
    """Physics steps of ``genome``'s episode in which the arm touches ``geoms``."""
    base = env.unwrapped
    base.reset(seed=0)
    steps, m, d = 0, base.model, base.data
    for action in np.asarray(genome).reshape(base.n_waypoints, -1):
        target = base._low + (np.clip(action, -1, 1) + 1) / 2 * (base._high - base._low)
        start = base._target
        for k in range(1, base.frames_per_waypoint + 1):
            d.ctrl[base._actuators] = start + (target - start) * k / base.frames_per_waypoint
            for _ in range(base.steps_per_frame):
                mujoco.mj_step(m, d)
                steps += any(c.geom1 in geoms or c.geom2 in geoms for c in d.contact[:d.ncon])
        base._target = target
    return steps


@pytest.mark.parametrize("action", ["move", "wax"])
def test_the_nominal_motion_hits_the_block_and_the_block_is_off_the_objects_path(action):
    """Replayed in the blocked scene (the demonstrated motion through inverse
    kinematics), the arm runs into the box; the object's demonstrated path
    (its centre, and the corners of its 12 x 8 x 4 cm box) stays 9 cm and
    more from it, and in the nominal scene nothing is there."""
    spec = cgda_gym.get_action(action)
    blocked = CGDAEnv(action=action, variant="blocked")
    # the action's own joints first (the genome's columns keep their meaning), then the extra one
    assert blocked.joints == ("shoulder_pitch", "shoulder_roll", "elbow_pitch", "shoulder_yaw")
    geoms = set(obstacle_geoms(blocked.model, blocked.scene.variant).tolist())
    assert contacts_with(blocked, imitate(blocked).genome, geoms) > 10
    path = spec.generalization.select(["x", "y", "z"]).g(np.linspace(0, 1, 200))
    assert min(box_distance(p, BLOCK) for p in path) > 0.09 + np.linalg.norm([0.06, 0.04, 0.02])
    nominal = CGDAEnv(action=action)
    assert nominal.model.ngeom == blocked.model.ngeom - 1 and nominal.variant == "nominal"
    # the env counts the camera frames that end in contact with the box: the score cannot see them
    info = rollout(blocked, imitate(blocked).genome)[1]
    frames = len(info["trajectory"].values) - 1
    assert 5 < info["obstacle_frames"] <= frames
    free = rollout(nominal, imitate(nominal).genome)[1]
    assert "obstacle_frames" not in free
    # held by the box, the replayed motion lands several times the person's D from the
    # effect (WAX 3.3, MOVE 5.2); without it, it comes within the person's
    assert blocked.judge.score(info["trajectory"]).ratios["D"] > 2.5
    assert nominal.judge.score(free["trajectory"]).ratios["D"] < 1.0


def test_a_variants_fingerprint_is_its_world_not_its_words():
    """Variant.fingerprint changes with the world (a box moved) and not with
    the name or description; each shipped variant has its own."""
    blocked = get_variant("blocked")
    reworded = dataclasses.replace(blocked, name="other", description="the same box, other words")
    old_box = dataclasses.replace(BLOCK, position=(0.06, -0.45, 1.05))
    moved = dataclasses.replace(blocked, obstacles=(old_box,))
    assert reworded.fingerprint == blocked.fingerprint != moved.fingerprint
    assert len({v.fingerprint for v in VARIANTS.values()}) == len(VARIANTS)


def test_obstacle_cost_adds_the_share_of_frames_touching_to_the_objective_alone():
    """obstacle_cost=c: the objective grows by c times the share of the
    episode's camera frames that end touching the box, at the end of a
    sparse episode and summed by a dense one's rewards; the score does not
    change, nor does anything without an obstacle; a bad cost is refused."""
    genome = imitate(CGDAEnv(action="wax", variant="blocked")).genome
    runs = {}
    for cost in (0.0, 2.0):
        for mode in ("sparse", "dense"):
            env = CGDAEnv(action="wax", variant="blocked", objective="human-level+excess",
                          obstacle_cost=cost, reward_mode=mode)
            value, info = rollout(env, genome)
            runs[cost, mode] = (value, info["objective"], info["obstacle_frames"],
                                env.judge.score(info["trajectory"]).discrepancy)
    frames = runs[0.0, "sparse"][2]
    assert frames > 5
    free, paid = runs[0.0, "sparse"], runs[2.0, "sparse"]
    assert paid[1] == pytest.approx(free[1] + 2.0 * frames / 60, rel=1e-12)
    assert paid[3] == free[3]                                   # the score sees the effect alone
    assert runs[2.0, "dense"][1] == pytest.approx(paid[1], rel=1e-9)
    assert runs[2.0, "dense"][0] == pytest.approx(paid[1], rel=1e-9)   # minus the return: the objective
    home = GenomeSpace(CGDAEnv(action="wax")).home
    plain, costed = (rollout(CGDAEnv(action="wax", objective="human-level+excess", obstacle_cost=c),
                             home)[1]["objective"] for c in (0.0, 5.0))
    assert plain == costed
    for bad in (-1.0, float("nan"), float("inf"), True, "1"):
        with pytest.raises(ValueError, match="obstacle_cost must be a finite number from 0 to 1e\\+06"):
            CGDAEnv(action="wax", obstacle_cost=bad)


def test_the_shifted_start_starts_elsewhere_with_the_object_in_the_hand():
    """The arm starts 0.12 rad and -0.15 rad off home, the object where the
    grasp holds it (no jump when the physics starts), seen by the camera,
    centimetres from the nominal start; holding that pose keeps it still."""
    nominal, shifted = CGDAEnv(action="wax"), CGDAEnv(action="wax", variant="shifted-start")
    _, info_n = nominal.reset(seed=0)
    _, info_s = shifted.reset(seed=0)
    gap = np.linalg.norm(info_s["features"][:3] - info_n["features"][:3])
    assert 0.03 < gap < 0.12
    joints = shifted.scene.qpos_indices(["shoulder_pitch", "elbow_pitch"])
    np.testing.assert_allclose(shifted.data.qpos[joints] - nominal.data.qpos[joints], [0.12, -0.15], atol=0.02)
    held = rollout(shifted, GenomeSpace(shifted).home)[1]["trajectory"].values
    # before any physics, the object is where the grasp holds it in the shifted hand
    from cgda_gym.world.scene import Scene
    scene = Scene(variant="shifted-start")
    scene.start(cgda_gym.get_action("wax").start)
    mujoco.mj_forward(scene.model, scene.data)
    hand, body = scene.model.body("hand").id, scene.model.body("object").id
    in_hand = scene.data.xmat[hand].reshape(3, 3).T @ (scene.data.xpos[body] - scene.data.xpos[hand])
    np.testing.assert_allclose(in_hand, [0.036, 0.0, -0.06], atol=1e-6)   # scene.xml's grasp
    assert np.abs(held - held[0]).max() < 1e-3
    assert shifted.reference is nominal.reference or \
        np.array_equal(shifted.reference.g(np.linspace(0, 1, 5)), nominal.reference.g(np.linspace(0, 1, 5)))


def test_variants_are_named_and_a_wrong_name_is_refused_everywhere(tmp_path):
    assert list(VARIANTS) == ["nominal", "blocked", "shifted-start", "other-arm"]
    assert get_variant(None).name == "nominal" and get_variant("blocked").obstacles == (BLOCK,)
    with pytest.raises(ValueError, match="variant must be one of nominal, blocked, shifted-start, other-arm"):
        CGDAEnv(action="wax", variant="walled")
    with pytest.raises(ValueError, match="action 'wax2': variant must be one of"):
        dataclasses.replace(cgda_gym.get_action("wax"), name="wax2", variant="walled")
    spec = dataclasses.replace(cgda_gym.get_action("move"), name="move-blocked", variant="blocked")
    path = spec.save(tmp_path / "move-blocked.toml")
    assert 'variant = "blocked"' in path.read_text()
    env = CGDAEnv(action=str(path))
    assert env.variant == "blocked" and len(env.joints) == 4
    assert CGDAEnv(action=str(path), variant="nominal").variant == "nominal"   # the env's wins


def test_cgda_variants_lists_them_and_execute_takes_one(capsys, tmp_path):
    from cgda_gym.app.cli import main

    assert main(["variants"]) == 0
    out = capsys.readouterr().out
    assert all(line.split()[0] in VARIANTS for line in out.strip().splitlines())
    assert main(["execute", "--action", "move", "--agent", "replay", "--variant", "blocked",
                 "--out", str(tmp_path / "run")]) == 0
    import json
    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert result["config"]["env"]["variant"] == "blocked" and len(result["joints"]) == 4
    assert main(["execute", "--action", "move", "--variant", "blocked", "--env", "variant=nominal",
                 "--out", str(tmp_path / "other")]) == 2
    assert "--variant blocked and --env variant=nominal disagree" in capsys.readouterr().err


def test_bench_variant_is_refused_where_actions_set_their_own():
    from types import SimpleNamespace

    from cgda_gym.app.bench import BenchError, config_from_args

    args = SimpleNamespace(preset="robustness", config=None, actions=None, agents=None, seeds=None,
                           budget=None, workers=None, jobs=None, out=None, env=None, init=None, until=None,
                           variant="shifted-start")
    with pytest.raises(BenchError, match="actions set their own variant .*wax-blocked: blocked"):
        config_from_args(args)
    args.preset, args.actions, args.agents = None, ["wax"], ["replay"]
    assert config_from_args(args).env["variant"] == "shifted-start"
    args.env = ["variant=blocked"]
    with pytest.raises(BenchError, match="--variant shifted-start and --env variant=blocked disagree"):
        config_from_args(args)
