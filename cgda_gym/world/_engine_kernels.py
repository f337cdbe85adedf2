"""The compiled waypoint of :mod:`cgda_gym.world.engine`: a waypoint's frames,
physics and sensor, in one ``nogil`` call (numba, cached on disk).

Plain arrays and MuJoCo's own ``mj_step`` in, frame counts out; the engine
checks and interprets.
"""

import math

from numba import njit

from ._lean_kernels import FALLBACK, VISIBLE, observe_object


@njit(cache=True, nogil=True, inline="always")
def _step_frame(mj_step, model_address, data_address, nstep, ctrl, actuators, targets):
    """One frame's physics: the driven actuators' targets set to ``targets``,
    then ``nstep`` calls of ``mj_step`` (MuJoCo's C function, on the raw model
    and data)."""
    for j in range(actuators.shape[0]):
        ctrl[actuators[j]] = targets[j]
    for _ in range(nstep):
        mj_step(model_address, data_address)


@njit(cache=True, nogil=True)
def physics_frames(mj_step, model_address, data_address, nstep, ctrl, actuators, ramp):
    """A waypoint's physics alone, frame by frame as :func:`run_frames` steps
    it, one frame per row of ``ramp`` (``benchmarks/bench_env.py``'s floor)."""
    for k in range(ramp.shape[0]):
        _step_frame(mj_step, model_address, data_address, nstep, ctrl, actuators, ramp[k])


@njit(cache=True, nogil=True)
def run_frames(mj_step, model_address, data_address, nstep, ctrl, actuators, ramp, first, qpos,
               sensor_args, observed, low, high, sensordata, touch):
    """Frames ``first``, ``first + 1``, ... of an episode, one per row of
    ``ramp``: for each, the frame's physics (:func:`_step_frame`), then the
    lean sensor's features of the frame written into ``observed[frame]`` and
    clipped into [``low``, ``high``], as the environment's step loop does
    frame by frame.

    A frame whose state is not finite keeps its row as it was (the episode is
    void). Stops after stepping a frame the lean sensor cannot cast (a
    geom that is not a primitive could be hit), before observing it. A frame
    touches an obstacle if any of the ``sensordata`` entries at ``touch``
    (the obstacles' contact sensors) counts a contact.

    Returns (frames done, status of the last frame done: 1 visible, 0 not,
    frames that touched an obstacle); frames done < ``len(ramp)``: the next
    frame is stepped, its touch counted, but not observed.
    """
    visible = 0
    touching = 0
    for k in range(ramp.shape[0]):
        _step_frame(mj_step, model_address, data_address, nstep, ctrl, actuators, ramp[k])
        for adr in touch:
            if sensordata[adr] > 0:
                touching += 1
                break
        total = 0.0
        for v in qpos:
            total += v
        if not math.isfinite(total):
            visible = 0
            continue
        row = observed[first + k]
        status = observe_object(*sensor_args, row)
        if status == FALLBACK:
            return k, visible, touching
        visible = 1 if status == VISIBLE else 0
        for i in range(row.shape[0]):   # np.clip's values, NaN kept
            if row[i] < low[i]:
                row[i] = low[i]
            elif row[i] > high[i]:
                row[i] = high[i]
    return ramp.shape[0], visible, touching
