"""Random scene poses for the camera and feature tests: the arm in a safe box
around `home` with the object where the weld holds it, the object free
anywhere near home, or the object on the ray of a border pixel."""

import mujoco
import numpy as np

from cgda_gym.resources import asset_path

SAFE_ARM_BOX = {  # joint values around `home` where the arm touches neither table nor trunk
    "shoulder_pitch": (0.05, 0.6),
    "shoulder_roll": (0.0, 0.45),
    "shoulder_yaw": (-0.3, 0.4),
    "elbow_pitch": (1.45, 2.1),
    "wrist_yaw": (-1.6, 1.6),
    "wrist_pitch": (-1.0, 0.0),
}
ROBOT_GROUP = 1  # geom group of the robot's geoms (teo_arm.xml)


def load_model():
    return mujoco.MjModel.from_xml_path(str(asset_path("scene.xml")))


def to_home(model, data):
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)


def scene_with_mesh(place) -> mujoco.MjModel:
    """The scene with a small mesh wedge (no contacts) at ``place``: a geom the
    lean sensor does not cast, so a frame whose object window it reaches falls
    back to mj_multiRay (at [1.0, -0.23, 1.22] it is between the camera and
    the object at home)."""
    spec = mujoco.MjSpec.from_file(str(asset_path("scene.xml")))
    mesh = spec.add_mesh()
    mesh.name = "wedge"
    mesh.uservert = [0, 0, 0, 0.05, 0, 0, 0, 0.05, 0, 0, 0, 0.05]
    shard = spec.worldbody.add_geom()
    shard.name, shard.type, shard.meshname = "shard", mujoco.mjtGeom.mjGEOM_MESH, "wedge"
    shard.contype = shard.conaffinity = 0
    shard.pos = list(place)
    return spec.compile()


def object_qpos_adr(model):
    return model.jnt_qposadr[model.joint("object_free").id]


def random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def grasp_pose(model, data, rng, cam=None):
    """Random arm pose in the safe box; the object where the `grasp` weld holds it."""
    to_home(model, data)
    for joint, (lo, hi) in SAFE_ARM_BOX.items():
        data.qpos[model.jnt_qposadr[model.joint(joint).id]] = rng.uniform(lo, hi)
    mujoco.mj_kinematics(model, data)
    hand = model.body("hand").id
    weld = model.equality("grasp").data  # weld: [3:6] relpos, [6:10] relquat of object in hand
    a = object_qpos_adr(model)
    data.qpos[a:a + 3] = data.xpos[hand] + data.xmat[hand].reshape(3, 3) @ weld[3:6]
    mujoco.mju_mulQuat(data.qpos[a + 3:a + 7], data.xquat[hand], weld[6:10])
    mujoco.mj_forward(model, data)


def free_pose(model, data, rng, cam=None):
    """Arm at home; the object anywhere within 0.15 m of its home position, any orientation."""
    to_home(model, data)
    a = object_qpos_adr(model)
    data.qpos[a:a + 3] = model.key("home").qpos[a:a + 3] + rng.uniform(-0.15, 0.15, 3)
    data.qpos[a + 3:a + 7] = random_quat(rng)
    mujoco.mj_forward(model, data)


def edge_pose(model, data, rng, cam):
    """Arm at home; the object centred on the ray of a random border pixel, 1.0 to 1.6 m away."""
    to_home(model, data)
    intr = cam.intrinsics
    row, col = rng.uniform(0, intr.height - 1), rng.uniform(0, intr.width - 1)
    side = rng.integers(4)
    row = {0: 0.0, 1: intr.height - 1.0}.get(side, row)
    col = {2: 0.0, 3: intr.width - 1.0}.get(side, col)
    ray = intr.rays(np.array([row]), np.array([col]))[0]
    pos, mat = cam.pose(data)
    a = object_qpos_adr(model)
    data.qpos[a:a + 3] = pos + mat @ ray * rng.uniform(1.0, 1.6)
    data.qpos[a + 3:a + 7] = random_quat(rng)
    mujoco.mj_forward(model, data)


POSES = (grasp_pose, free_pose, edge_pose)


def random_poses(model, data, cam, seed, n):
    """Set n random poses in turn (cycling through POSES), yielding each pose's kind."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        kind = POSES[i % len(POSES)]
        kind(model, data, rng, cam)
        yield kind.__name__
