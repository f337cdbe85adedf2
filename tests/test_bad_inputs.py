"""Every bad input of issue 11, tried as a hostile user would: the command
line answers with exit status 2, no traceback, and one message naming the
file (line, column) or the argument at fault; the library raises a clear
error. One table: input -> a fragment of what the user sees."""

import io
import json
import os
import pickle
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest

from agents.checkpoint import Checkpoint
from cgda_gym.app.cli import main
from cgda_gym.app.config import RunConfig
from cgda_gym.app.results import RunResult
from cgda_gym.core.generalization import Generalization
from cgda_gym.task.spec import StartState
from cgda_gym.validation import read_npz


def _env(**kwargs):
    from cgda_gym.task.env import CGDAEnv
    return CGDAEnv(**kwargs)


def _step_before_reset():
    env = _env()
    env.step(env.action_space.sample())


def _step_after_the_end():
    env = _env(n_waypoints=1)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape))
    env.step(np.zeros(env.action_space.shape))


def _complex_action():
    env = _env(n_waypoints=1)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape) * 1j)


def _far_object():
    from cgda_gym.task.registry import get_action
    from cgda_gym.task.spec import StartState
    far = get_action("move").with_options(name="far", start=StartState(grasped=False,
                                                                       object_position=(2.9, 0, 0.5)))
    _env(action=far).reset(seed=0)


def _spec_naming(reference):
    from cgda_gym.task.registry import get_action
    return get_action("wax").with_options(name="m", reference=reference, demonstrator=None)


#: (case, input, fragment of the message). A list is a command line (run
#: from the test's working folder, which holds the files named; {readonly}
#: is a folder nobody may write); a callable is a library call.
CASES = [
    # --- resuming: checkpoints hold data, and belong to their run.json
    ("resume an unset shell variable", ["execute", "--resume", ""],
     "--resume needs a folder"),
    ("resume with other run flags", ["execute", "--resume", "run-wax", "--agent", "cmaes",
                                     "--max-evals", "100"],
     "takes no other run options but a larger --max-evals (got --agent)"),
    ("resume with a flag at its default", ["execute", "--resume", "run-wax", "--agent", "ga"],
     "takes no other run options but a larger --max-evals (got --agent)"),
    ("resume with --env", ["execute", "--resume", "run-wax", "--env", "n_waypoints=3"],
     "takes no other run options but a larger --max-evals (got --env)"),
    ("resume with --overwrite", ["execute", "--resume", "run-wax", "--overwrite"],
     "takes no other run options but a larger --max-evals (got --overwrite)"),
    ("resume a folder that is no run", ["execute", "--resume", "."],
     ".: no run.json here; is this a cgda execute output folder?"),
    ("resume a pickled checkpoint", ["execute", "--resume", "run-pickled"],
     "checkpoint.npz: not a checkpoint archive (.npz); a pickled checkpoint of cgda-gym 0.1"),
    ("resume a legacy checkpoint.pkl", ["execute", "--resume", "run-legacy"],
     "checkpoint.pkl is a pickled checkpoint of cgda-gym 0.1, which is not read"),
    ("resume a truncated checkpoint", ["execute", "--resume", "run-truncated"],
     "run-truncated/checkpoint.npz: not a readable checkpoint (BadZipFile"),
    ("resume a WAX checkpoint under a ROTATE run.json", ["execute", "--resume", "run-mixed"],
     "checkpoint.npz was written for action 'wax', run.json says 'rotate'"),
    ("resume a GA checkpoint under a CMA-ES run.json", ["execute", "--resume", "run-agents"],
     "checkpoint.npz was written for agent 'ga', run.json says 'cmaes'"),
    ("resume a run.json that is not JSON", ["execute", "--resume", "run-badjson"],
     "run-badjson/run.json: not valid JSON"),
    # --- a fresh run into a folder that holds another
    ("execute into a folder holding another run", ["execute", "--agent", "cmaes", "--out", "run-wax"],
     "run-wax holds a run with other settings (agent 'ga' there, 'cmaes' here): add --overwrite"),
    ("execute into a folder holding this run unfinished", ["execute", "--out", "run-wax"],
     "run-wax holds this run, unfinished: continue it with cgda execute --resume run-wax"),
    # --- where the output goes
    ("--out at an existing file", ["execute", "--out", "good.csv"],
     "--out good.csv: exists and is not a folder"),
    ("--out in a read-only place", ["execute", "--out", "{readonly}"],
     "cannot create the folder"),
    ("--out under a file", ["execute", "--out", "good.csv/run"],
     "--out good.csv/run: cannot create the folder (Not a directory)"),
    # --- run settings
    ("--workers 1000", ["execute", "--workers", "1000", "--out", "w"],
     "workers=1000 is more than the"),
    ("--backend nope", ["execute", "--backend", "nope", "--out", "n"], "backend must be one of"),
    ("--ray-address with another backend", ["execute", "--ray-address", "127.0.0.1:1", "--backend",
                                            "process", "--workers", "2", "--out", "n"],
     "ray_address is for the ray backend, not 'process'"),
    ("--ray-address ''", ["execute", "--ray-address", ""],
     "ray_address must be a non-empty string or None"),
    ("--max-evals 0", ["execute", "--max-evals", "0"], "max_evals must be an integer from 1 to 1000000000"),
    ("--seed -1", ["execute", "--seed", "-1"], "seed must be an integer from 0 to 4294967295, got -1"),
    ("--batch 100000", ["execute", "--batch", "100000"], "batch must be an integer from 1 to 10000"),
    ("--agent nope", ["execute", "--agent", "nope", "--out", "n"], "no agent named 'nope'"),
    ("an unknown agent option", ["execute", "--agent-option", "popsize=3", "--out", "n"],
     "agent options {'popsize': 3}: TournamentGA.__init__() got an unexpected keyword"),
    ("an unknown environment option", ["execute", "--env", "colour=1", "--out", "n"],
     "'colour': 1}: CGDAEnv.__init__() got an unexpected keyword"),
    ("--env KEY without =", ["execute", "--env", "n_waypoints"], "--env 'n_waypoints': expected KEY=VALUE"),
    ("--env camera_noise=yes", ["execute", "--env", "camera_noise=yes", "--out", "n"],
     "camera_noise must be True or False, got 'yes'"),
    ("--env duplicate features", ["execute", "--env", 'features=["x","x"]', "--out", "n"],
     "features ['x', 'x'] name a feature twice"),
    ("--env a billion waypoints", ["execute", "--env", "n_waypoints=1000000000", "--out", "n"],
     "would take 1000000001 camera frames and 10000000010 physics steps; the limits are 10000 "
     "frames and 1000000 steps"),
    ("--env one frame per 1000 s", ["execute", "--env", "sample_rate=0.001", "--out", "n"],
     "the limits are 10000 frames and 1000000 steps"),
    ("--env a huge camera", ["execute", "--env", "camera_resolution=[100000,100000]", "--out", "n"],
     "camera resolution 100000x100000 outside 1x1 to 640x480"),
    ("--env a huge render", ["execute", "--env", "render_resolution=[100000,5]", "--out", "n"],
     "render_resolution 100000x5 outside 1x1 to 1280x960"),
    ("--env camera_resolution=5", ["execute", "--env", "camera_resolution=5", "--out", "n"],
     "camera_resolution must be (width, height), two integers, got 5"),
    ("--env action=move", ["execute", "--env", "action=move"], "are set by the run itself"),
    ("--env render_mode=human", ["execute", "--env", "render_mode=human"],
     "are set by the run itself: render_mode: a run renders its video with --video"),
    ("--env features=x,y,z", ["execute", "--env", "features=x,y,z", "--out", "n"],
     """--env features=x,y,z: features takes a list, written as JSON: --env features='["x","y","z"]'"""),
    ("--env camera_resolution=160x120", ["execute", "--env", "camera_resolution=160x120", "--out", "n"],
     "--env camera_resolution=160x120: camera_resolution takes a list, written as JSON: --env "
     "camera_resolution=[160,120]"),
    ("bench --env joints=a,b", ["bench", "--actions", "wax", "--agents", "cmaes", "--env", "joints=a,b",
                                "--dry-run"], "joints takes a list, written as JSON"),
    ("--env joints that the arm has not", ["execute", "--env", 'joints=["x"]', "--out", "n"],
     "action 'wax' with the environment options {'joints': ['x']}: joints must be distinct arm joints"),
    ("--env tracked_body that the scene has not", ["execute", "--env", "tracked_body=nosuch", "--out", "n"],
     "action 'wax' with the environment options {'tracked_body': 'nosuch'}: no body named 'nosuch'"),
    ("--agent-option that the agent has not", ["execute", "--agent-option", "nosuch=1", "--out", "n"],
     "unexpected keyword argument 'nosuch'; the options each agent takes: cgda execute --help-agents"),
    ("score a folder that is not there", ["score", "nosuchfolder"],
     "nosuchfolder: no such folder; give a cgda execute output folder"),
    ("resume a folder that is not there", ["execute", "--resume", "nosuchfolder"],
     "nosuchfolder: no such folder; give a cgda execute output folder"),
    ("a demonstration given twice", ["generalize", "a.csv", "a.csv", "-o", "g.npz"],
     "error: a.csv given more than once to generalize; give each demonstration once"),
    ("a generalization of 1e6 s as --action", ["execute", "--action", "day.npz", "--out", "n"],
     "over the 'day' reference's 1e+06 s, at 10 frames per second and 10 physics steps per "
     "frame, would take 10000001 camera frames"),
    # --- files (the readers' checks, seen from the command line)
    ("generalize a corrupt .npz", ["generalize", "corrupt.npz", "-o", "g.npz"],
     "corrupt.npz: not a readable .npz archive"),
    ("recognize against a corrupt .npz", ["recognize", "--reference", "x=corrupt.npz", "good.csv"],
     "corrupt.npz: not a readable .npz archive"),
    ("recognize against a complex .npz", ["recognize", "--reference", "x=complex.npz", "good.csv"],
     "complex.npz: array 'values' is complex (complex128); only real numbers are accepted"),
    ("generalize a complex .npz", ["generalize", "complex.npz", "-o", "g.npz"],
     "complex.npz: array 'values' is complex"),
    ("generalize a binary file", ["generalize", "binary.csv", "-o", "g.npz"],
     "binary.csv: not UTF-8 text: a binary file (NUL byte at offset 11, line 3)"),
    ("generalize --names ''", ["generalize", "good.csv", "--names", "", "-o", "g.npz"],
     "--names '': give a name for every feature column, separated by commas"),
    ("generalize a Latin-1 file", ["generalize", "latin1.csv", "-o", "g.npz"],
     "latin1.csv: not UTF-8 text: byte 0xe9 at offset 16 (line 3)"),
    ("a header-less CSV with a bad first row", ["generalize", "headerless.csv", "-o", "g.npz"],
     "headerless.csv, line 1, column 2: not a number"),
    ("generalize a missing file", ["generalize", "missing.csv", "-o", "g.npz"],
     "missing.csv: no such trajectory file"),
    ("--interval 1e-300", ["generalize", "good.csv", "-o", "g.npz", "--interval", "1e-300"],
     "more intervals than the 3 samples of the demonstrations; K must be at most 3"),
    ("--n-intervals 10**12", ["generalize", "good.csv", "-o", "g.npz", "--n-intervals", "1000000000000"],
     "--n-intervals 1000000000000: more intervals than the 3 samples"),
    ("--interval nan", ["generalize", "good.csv", "-o", "g.npz", "--interval", "nan"],
     "interval must be a positive number of seconds, got nan"),
    ("a repeated --reference NAME=", ["recognize", "--reference", "x=good.csv", "--reference",
                                      "x=good.csv", "good.csv"],
     "--reference 'x=good.csv': an action named 'x' is given twice"),
    ("--window -1", ["recognize", "--reference", "x=good.csv", "good.csv", "--window", "-1"],
     "window (the Sakoe-Chiba radius, in samples) must be an integer >= 0, got -1"),
    # --- demonstrations
    ("cgda demos -n -1", ["demos", "--action", "wax", "-n", "-1", "-o", "d"],
     "argument -n: must be an integer from 1 to 1000, got -1"),
    ("cgda demos --seed -1", ["demos", "--action", "wax", "--seed", "-1", "-o", "d"],
     "argument --seed: must be an integer >= 0, got -1"),
    ("cgda demos: a huge camera", ["demos", "--action", "wax", "-n", "1", "-o", "d", "--resolution",
                                   "100000x100000"],
     "camera resolution 100000x100000 outside 1x1 to 640x480"),
    ("cgda demo-recognition -n 1", ["demo-recognition", "-n", "1"],
     "argument -n: must be an integer from 2 to 1000, got 1"),
    # --- the environment from Python
    ("CGDAEnv(action=None)", lambda: _env(action=None), "action must be an ActionSpec, a name or a path"),
    ('CGDAEnv(camera_noise="yes")', lambda: _env(camera_noise="yes"), "camera_noise must be True or False"),
    ('CGDAEnv(ground_truth="no")', lambda: _env(ground_truth="no"), "ground_truth must be True or False"),
    ('CGDAEnv(features=["x", "x"])', lambda: _env(features=["x", "x"]), "name a feature twice"),
    ("CGDAEnv(n_waypoints=10**12)", lambda: _env(n_waypoints=10 ** 12), "the limits are 10000 frames"),
    ("CGDAEnv(timestep=1e-9)", lambda: _env(timestep=1e-9), "the limits are 10000 frames and 1000000 steps"),
    ("step() before reset()", _step_before_reset, "step() before reset() or after the episode ended"),
    ("step() after the episode ended", _step_after_the_end, "call reset()"),
    # --- issue 20: spec files reach only their own folder, and say what is wrong
    ("a spec naming an absolute path", ["execute", "--action", "specs/abs.toml", "--out", "n"],
     "reference '/etc/passwd' is an absolute path; a file named here must lie in"),
    ("a spec's held_out naming an absolute path", ["execute", "--action", "specs/abs-held.toml",
                                                   "--out", "n"],
     "held_out '/etc/passwd' is an absolute path"),
    ("a spec reaching up with ..", ["execute", "--action", "specs/up.toml", "--out", "n"],
     "reference '../day.npz' reaches outside"),
    ("a spec reaching out by a symbolic link", ["execute", "--action", "specs/link.toml", "--out", "n"],
     "reference 'link.npz' reaches outside"),
    ("a spec naming a missing reference", ["execute", "--action", "specs/missing.toml", "--out", "n"],
     "reference 'nope.npz': no such file"),
    ("saving a spec that names a missing reference", lambda: _spec_naming("nope.npz").save("m.toml"),
     "action 'm': its reference 'nope.npz' is no file; a spec file can name only files that exist"),
    ("a spec with format_version = true", ["execute", "--action", "specs/true.toml", "--out", "n"],
     "format_version True; this cgda-gym reads version 1"),
    ('a spec with paints = "no"', ["execute", "--action", "specs/paints.toml", "--out", "n"],
     "paints must be True or False (true or false in TOML and JSON), got 'no'"),
    ('a spec with tracked_body = "world"', ["execute", "--action", "specs/world.toml", "--out", "n"],
     "tracked_body must name a body of the scene that the camera tracks"),
    ("a spec file of 2 MiB", ["execute", "--action", "specs/huge.toml", "--out", "n"],
     "more than the 1,048,576 of a spec file (cgda_gym.limits.MAX_SPEC_FILE_BYTES)"),
    ('a spec with start.grasped = "yes"', ["execute", "--action", "specs/grasp.toml", "--out", "n"],
     "specs/grasp.toml: StartState.grasped must be True or False, got 'yes'"),
    ("a spec whose object the camera never sees", ["execute", "--action", "specs/far.toml", "--agent",
                                                   "random", "--max-evals", "5", "--out", "n",
                                                   "--env", "objective=paper"],
     "the tracked body 'object' is not visible to the camera at the start of the 'a' action"),
    ("--env tracked_body=world", ["execute", "--env", "tracked_body=world", "--out", "n"],
     "the body 'world' is the fixed world, not an object the camera can track"),
    ("a bench config with out = 5", ["bench", "--config", "out5.toml"],
     "out5.toml: out must be a folder's path (a string), got 5"),
    ("a run.json with format_version true", ["execute", "--resume", "run-true"],
     "run-true/run.json: format_version True; this cgda-gym reads version 1"),
    # --- issue 20: bounded inputs, checked before anything large is allocated or solved
    ("a reference of K = 2000 points", ["execute", "--action", "bigk.npz", "--out", "n"],
     "bigk.npz: 2,000 points K, more than the 1,000 cgda-gym reads (cgda_gym.limits.MAX_REFERENCE_POINTS)"),
    ("an .npz array header claiming 10**12 values", ["generalize", "bomb.npz", "-o", "g.npz"],
     "bomb.npz: array 'values' of shape (1000000000000,) (float64) would take 8,000,000,000,000 bytes"),
    ("a trajectory of 300,000 samples", ["generalize", "long.npz", "-o", "g.npz"],
     "long.npz: 300,000 samples, more than the 200,000 cgda-gym reads"),
    ("read_npz: members declaring more than the limit",
     lambda: read_npz("good.npz", max_total_bytes=10), "its members declare"),
    # --- issue 20: agent options, checked by the agent before anything runs
    ("cmaes sigma0=-1", ["execute", "--agent", "cmaes", "--agent-option", "sigma0=-1", "--out", "n"],
     "cmaes: sigma0 (the initial step size) must be a finite number > 0 and <= 2, got -1"),
    ("cmaes sigma0=nan", ["execute", "--agent", "cmaes", "--agent-option", "sigma0=NaN", "--out", "n"],
     "agent_options.sigma0 must be a finite number, got nan"),
    ("ng:NGOpt budget=10**20", ["execute", "--agent", "ng:NGOpt", "--agent-option",
                                "budget=100000000000000000000", "--out", "n"],
     "agent 'ng:NGOpt': budget must be an integer from 1 to 1000000000, got 100000000000000000000"),
    ("ga population=10**8", ["execute", "--agent", "ga", "--agent-option", "population=100000000",
                             "--out", "n"],
     "agent 'ga': population must be an integer from 1 to 100000, got 100000000"),
    ("random population=0", ["execute", "--agent", "random", "--max-evals", "5", "--agent-option",
                             "population=0", "--out", "n"],
     "agent 'random': population must be an integer from 1 to 100000, got 0"),
    ("--env reset_noise_scale=1e308", ["execute", "--env", "reset_noise_scale=1e308", "--out", "n"],
     "reset_noise_scale (radians) must be a finite number from 0 to 3.14159, got 1e+308"),
    # --- issue 20: a bench is checked as a whole before its first job
    ("a bench config with seeds = 5", ["bench", "--config", "seeds5.toml", "--out", "b"],
     "seeds must be a non-empty list of integers >= 0 (e.g. seeds = [0, 1, 2]), got 5"),
    ("cgda bench --jobs 1000", ["bench", "--actions", "wax", "--agents", "random", "--budget", "20",
                                "--jobs", "1000", "--out", "b"],
     "jobs must be an integer from 1 to 64, got 1000"),
    ("a bench with an unknown action", ["bench", "--actions", "nope", "--agents", "random",
                                        "--budget", "20", "--out", "b"],
     "job nope-random-0 (nope / random): action must be one of"),
    ("a bench with a bad agent option", ["bench", "--actions", "wax", "--agents", "cmaes:sigma0=-1",
                                         "--budget", "20", "--out", "b"],
     "(wax / cmaes:sigma0=-1): cmaes: sigma0 (the initial step size) must be a finite number > 0"),
    ("a bench with more workers than cores", ["bench", "--actions", "wax", "--agents", "random",
                                              "--budget", "20", "--workers", "1000", "--out", "b"],
     "workers=1000 per job is more than the"),
    # --- issue 20 (and 19's item 6): what a user gets wrong says how to fix it
    ("recognize a query of other features", ["recognize", "--reference", "x=good.csv", "two.csv"],
     "two.csv: its features ['x', 'y'] are not the features of the reference 'x' (['x']): compare "
     "the ones they share with --features x"),
    ("a complex action", _complex_action, "action must hold real numbers, got dtype complex128"),
    ("an object the camera never sees", _far_object,
     "the tracked body 'object' is not visible to the camera at the start of the 'far' action: it "
     "is at ("),   # released there, it has rolled a little by the settled start
    ("an object started a million metres away", lambda: StartState(grasped=False, object_position=(1e6, 0, 1)),
     "StartState.object_position: x 1e+06 m is outside the scene the camera observes (x (-3.0, 3.0), "
     "y (-3.0, 3.0), z (-1.0, 4.0) m): positions are in metres"),
    # --- issue 20, second hostile pass: stored files edited by hand, and inputs nested or huge
    ("cgda score: score.json format_version 2.0", ["score", "score-v2.0"],
     "score-v2.0/score.json: format_version 2.0; this cgda-gym reads version 2"),
    ("cgda score: score.json without objective", ["score", "score-noobjective"],
     "score-noobjective/score.json: missing ['objective']"),
    ("cgda score: score.json with an unknown objective", ["score", "score-objective"],
     "score-objective/score.json: objective must be one of 'paper'"),
    ("cgda score: score.json with an unknown key", ["score", "score-colour"],
     "score-colour/score.json: unknown keys ['colour']"),
    ("cgda score: score.json path_features []", ["score", "score-nopath"],
     "path_features must be a non-empty list of distinct feature names, got []"),
    ("cgda score: score.json path_features twice", ["score", "score-twice"],
     "path_features must be a non-empty list of distinct feature names, got ['x', 'x']"),
    ("cgda score: score.json path_features NaN", ["score", "score-nan"],
     "path_features must be a non-empty list of distinct feature names, got nan"),
    ("cgda score: score.json in_place 1", ["score", "score-inplace"],
     "score-inplace/score.json: in_place must be True or False"),
    ("cgda score: score.json nested 100,000 deep", ["score", "score-deep"],
     "score-deep/score.json: not valid JSON: it nests lists or tables too deeply"),
    ("cgda score: score.json not UTF-8", ["score", "score-binary"],
     "score-binary/score.json: not UTF-8 text"),
    ("cgda score: score.json a folder", ["score", "score-folder"],
     "score-folder: no score.json here"),
    ("a run.json nested 100,000 deep", ["execute", "--resume", "run-deep"],
     "run-deep/run.json: not valid JSON: it nests lists or tables too deeply"),
    ("a spec file nested 100,000 deep", ["execute", "--action", "specs/deep.json", "--out", "n"],
     "specs/deep.json: not valid JSON: it nests lists or tables too deeply"),
    ("a bench config nested 100,000 deep", ["bench", "--config", "deep.toml"],
     "deep.toml: not valid TOML: it nests lists or tables too deeply"),
    ("a bench config that is not UTF-8", ["bench", "--config", "latin1.csv"],
     "latin1.csv: not UTF-8 text"),
    ("a bench config that is a folder", ["bench", "--config", "specs"], "specs: is a folder, not a bench config"),
    ("a bench config of 2 MiB", ["bench", "--config", "specs/huge.toml"],
     "more than the 1,048,576 bytes a bench config may hold"),
    ("--env a value nested 100,000 deep", ["execute", "--env", "features=" + "[" * 100_000 + "]" * 100_000],
     "--env features=...: its value nests lists or tables too deeply"),
    ("--agent-option a value nested 100,000 deep", ["execute", "--agent-option",
                                                    "sigma0=" + "[" * 100_000 + "]" * 100_000],
     "--agent-option sigma0=...: its value nests lists or tables too deeply"),
    ("generalize values of 1e308 (their squares overflow)", ["generalize", "e308.csv", "good.csv", "-o",
                                                             "g.npz"],
     "x reaches 1e+308, but only"),   # checked against the other demonstration before any arithmetic
    ("cgda bench --out ''", ["bench", "--actions", "wax", "--agents", "random", "--budget", "20",
                             "--out", ""],
     "out must be a folder's path (a string), got ''"),
    ("result.json with score.human = 5", lambda: RunResult.read("result-human.json"),
     "result-human.json: score.human must be an object or null"),
    ("result.json with score.stray_m NaN", lambda: RunResult.read("result-stray.json"),
     "result-stray.json: score.stray_m must be a finite number, got nan"),
    ("result.json without score.above_human", lambda: RunResult.read("result-above.json"),
     "result-above.json: score.above_human must be a list of measure names"),
    ("result.json nested 100,000 deep", lambda: RunResult.read("result-deep.json"),
     "result-deep.json: not valid JSON: it nests lists or tables too deeply"),
    # --- hostile pass 3: what is not a list of names, outputs checked before any work, seeds bounded
    ("--env joints=5", ["execute", "--env", "joints=5", "--out", "n"],
     "joints must be a list of joint names, e.g. ['shoulder_pitch', 'shoulder_roll', 'elbow_pitch'], "
     "got 5"),
    ("--env features=5", ["execute", "--env", "features=5", "--out", "n"],
     "features must be a list of feature names, e.g. ['x', 'y', 'z'], got 5"),
    ("generalize -o a folder", ["generalize", "good.csv", "-o", "specs"],
     "-o specs: is a folder; give the path of the generalization file to write"),
    ("generalize -o x.csv", ["generalize", "good.csv", "-o", "x.csv"],
     "-o x.csv: a generalization is written as .npz"),
    ("generalize --plot x.csv (nothing saved first)", ["generalize", "good.csv", "-o", "g.npz", "--plot",
                                                       "x.csv"],
     "--plot x.csv: a figure is written as .avif, .eps"),
    ("generalize --plot a folder", ["generalize", "good.csv", "-o", "g.npz", "--plot", "specs"],
     "--plot specs: is a folder; give the path of the figure file to write"),
    ("--seed 10**30", ["execute", "--seed", str(10 ** 30), "--out", "n"],
     f"seed must be an integer from 0 to 4294967295, got {10 ** 30}"),
    ("a bench seed of 2**32", ["bench", "--actions", "wax", "--agents", "random", "--budget", "20",
                               "--seeds", "4294967296", "--out", "b"],
     "each seed must be an integer from 0 to 4294967295, got 4294967296"),
    ("cgda bench --out a folder of the user's files", ["bench", "--actions", "wax", "--agents", "random",
                                                       "--budget", "20", "--env", "n_waypoints=3",
                                                       "--out", "specs"],
     "--out specs is not empty (abs-held.toml, abs.toml, deep.json, far.toml, grasp.toml and"),
]


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """A working folder holding the files the table names."""
    (tmp_path / "good.csv").write_text("time,x\n0,1\n1,2\n2,3\n")
    (tmp_path / "corrupt.npz").write_bytes(b"PK\x03\x04 not really a zip archive")
    (tmp_path / "binary.csv").write_bytes(b"time,x\n0,1\n\x00\x01\x02")
    (tmp_path / "latin1.csv").write_bytes("time,x\n0,1\n1,caf\xe9\n".encode("latin-1"))
    (tmp_path / "headerless.csv").write_text("0,1,oops\n1,2,3\n2,3,4\n")
    np.savez(tmp_path / "complex.npz", times=np.arange(3.0), values=np.ones((3, 1)) * (1 + 2j),
             names=np.array(["x"]))
    Generalization(np.array([[0.0, 0, 0], [0.1, 0.1, 0.1], [0.2, 0.2, 0.2]]),
                   np.array([0.1, 0.5, 0.9]), 1e6, ["x", "y", "z"]).save(tmp_path / "day.npz")
    wax = RunConfig(out="run-wax")
    for name, config, recorded in [("run-wax", wax, wax), ("run-truncated", wax, wax),
                                   ("run-mixed", RunConfig(action="rotate"), wax),
                                   ("run-agents", RunConfig(agent="cmaes"), wax.__class__(agent="ga"))]:
        folder = tmp_path / name
        folder.mkdir()
        (folder / "run.json").write_text(config.to_json())
        log = Checkpoint(agent="agents.ga:TournamentGA", dimension=30, settings=recorded.settings())
        log.record(np.zeros((20, 30)), np.ones(20), 20)
        log.save(folder / "checkpoint.npz", wall_time_s=1.0)
    truncated = tmp_path / "run-truncated" / "checkpoint.npz"
    truncated.write_bytes(truncated.read_bytes()[:200])
    for name, file in [("run-pickled", "checkpoint.npz"), ("run-legacy", "checkpoint.pkl")]:
        (tmp_path / name).mkdir()
        (tmp_path / name / "run.json").write_text(wax.to_json())
        (tmp_path / name / file).write_bytes(pickle.dumps({"agent": None, "wall_time_s": 0.0}))
    (tmp_path / "run-badjson").mkdir()
    (tmp_path / "run-badjson" / "run.json").write_text('{"action": "wax",')
    _issue_20_files(tmp_path)
    if os.geteuid() == 0:  # root writes anywhere chmod allows: take a file system that refuses
        readonly = "/sys/cgda-gym-test-run"
    else:
        (tmp_path / "ro").mkdir()
        (tmp_path / "ro").chmod(stat.S_IRUSR | stat.S_IXUSR)
        readonly = str(tmp_path / "ro" / "run")
    monkeypatch.chdir(tmp_path)
    yield {"readonly": readonly}
    if (tmp_path / "ro").exists():
        (tmp_path / "ro").chmod(stat.S_IRWXU)


def _issue_20_files(tmp_path):
    """Spec files that reach out of their folder or say something wrong, and
    archives that are too large to read."""
    specs = tmp_path / "specs"
    specs.mkdir()
    (specs / "ref.npz").write_bytes((tmp_path / "day.npz").read_bytes())
    (specs / "link.npz").symlink_to(tmp_path / "day.npz")
    Generalization(np.array([[0.4, 0.0, 0.9], [0.45, 0.05, 0.95], [0.4, 0.1, 0.9]]),
                   np.array([0.1, 0.5, 0.9]), 4.0, ["x", "y", "z"]).save(specs / "wax.npz")
    head = 'format_version = 1\nname = "a"\nfeatures = ["x", "y", "z"]\n'
    for name, text in [("abs", 'reference = "/etc/passwd"\n'),
                       ("abs-held", 'reference = "ref.npz"\nheld_out = "/etc/passwd"\n'),
                       ("up", 'reference = "../day.npz"\n'), ("link", 'reference = "link.npz"\n'),
                       ("missing", 'reference = "nope.npz"\n'),
                       ("paints", 'reference = "ref.npz"\npaints = "no"\n'),
                       ("world", 'reference = "ref.npz"\ntracked_body = "world"\n'),
                       ("grasp", 'reference = "ref.npz"\n[start]\ngrasped = "yes"\n'),
                       ("far", 'reference = "wax.npz"\n[start]\ngrasped = false\n'
                               'object_position = [2.9, 0.0, 0.5]\n')]:
        (specs / f"{name}.toml").write_text(head + text)
    (specs / "true.toml").write_text(head.replace("= 1", "= true") + 'reference = "ref.npz"\n')
    (specs / "huge.toml").write_text(head + 'reference = "ref.npz"\n' + "# padding\n" * 2 ** 18)
    (tmp_path / "run-true").mkdir()
    (tmp_path / "run-true" / "run.json").write_text(
        RunConfig().to_json().replace('"format_version": 1', '"format_version": true'))
    k = 2000
    np.savez(tmp_path / "bigk.npz", format_version=np.array(1), points=np.zeros((k, 3)),
             times=np.linspace(0, 1, k), duration=np.array(1.0), names=np.array(["x", "y", "z"]),
             kernel=np.array("linear"))
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (10 ** 12,)})
    with zipfile.ZipFile(tmp_path / "bomb.npz", "w") as archive:
        archive.writestr("times.npy", _npy(np.arange(3.0)))
        archive.writestr("values.npy", header.getvalue() + b"\0" * 64)
    n = 300_000
    np.savez(tmp_path / "long.npz", times=np.arange(n, dtype=float), values=np.zeros((n, 1)))
    np.savez(tmp_path / "good.npz", times=np.arange(3.0), values=np.ones((3, 1)))
    (tmp_path / "two.csv").write_text("time,x,y\n0,1,2\n1,2,3\n2,3,4\n")
    (tmp_path / "out5.toml").write_text('out = 5\n[actions]\nwax = {}\n[agents]\nrandom = {}\n')
    (tmp_path / "seeds5.toml").write_text('seeds = 5\n[actions]\nwax = {}\n[agents]\nrandom = {}\n')
    _second_pass_files(tmp_path)


DEEP = "[" * 100_000 + "]" * 100_000


def _score_folders(tmp_path):
    """score-*: run folders (scored against WAX) whose score.json was edited."""
    import cgda_gym
    from cgda_gym.app.score import write_artifacts
    from cgda_gym.core.trajectory import FeatureTrajectory

    spec = cgda_gym.get_action("wax")
    tau = np.linspace(0.0, 1.0, 11)
    judge = spec.judge(tau)
    executed = FeatureTrajectory(tau * spec.generalization.duration, judge.reference_samples,
                                 judge.features)
    good = {"format_version": 2, "path_features": ["x", "y", "z"], "in_place": False,
            "objective": "human-level"}
    edits = {"v2.0": {"format_version": 2.0}, "objective": {"objective": "nope"},
             "colour": {"colour": 1}, "nopath": {"path_features": []},
             "twice": {"path_features": ["x", "x"]}, "inplace": {"in_place": 1}}
    for name, edit in [*edits.items(), *((n, None) for n in ("noobjective", "nan", "deep", "binary",
                                                              "folder"))]:
        folder = tmp_path / f"score-{name}"
        folder.mkdir()
        write_artifacts(folder, spec, judge, executed)
        score = folder / "score.json"
        if edit is not None:
            score.write_text(json.dumps({**good, **edit}))
    (tmp_path / "score-noobjective" / "score.json").write_text(
        json.dumps({k: v for k, v in good.items() if k != "objective"}))
    (tmp_path / "score-nan" / "score.json").write_text(
        json.dumps(good).replace('["x", "y", "z"]', "NaN"))
    (tmp_path / "score-deep" / "score.json").write_text(DEEP)
    (tmp_path / "score-binary" / "score.json").write_bytes(b"\xff\xfe{}")
    (tmp_path / "score-folder" / "score.json").unlink()
    (tmp_path / "score-folder" / "score.json").mkdir()


def _second_pass_files(tmp_path):
    _score_folders(tmp_path)
    (tmp_path / "run-deep").mkdir()
    (tmp_path / "run-deep" / "run.json").write_text(DEEP)
    (tmp_path / "specs" / "deep.json").write_text(DEEP)
    (tmp_path / "deep.toml").write_text("a = " + DEEP + "\n")
    (tmp_path / "e308.csv").write_text("time,x\n0,1\n1,1e308\n2,-1e308\n")
    result = _a_result()
    for name, edit in [("human", {"human": 5}), ("stray", {"stray_m": float("nan")}),
                       ("above", {"above_human": None})]:
        edited = {**result, "score": {**result["score"], **edit}}
        (tmp_path / f"result-{name}.json").write_text(json.dumps(edited))
    (tmp_path / "result-deep.json").write_text(DEEP)


def _a_result() -> dict:
    """A valid result.json's content (a RunResult's fields)."""
    score = {"discrepancy": 0.07, "discrepancy_per_feature": {"x": 0.07}, "time_error": 1.7,
             "path_error": 4.0, "path_features": ["x"], "stray_m": None,
             "human": {"source": "held-out repetition", "discrepancy": 0.01, "per_feature": {"x": 0.01},
                       "time_error": 1.0, "path_error": 0.9, "stray": None},
             "ratios": {"D": 7.0, "D[x]": 7.0, "time error": 1.7, "path error": 4.4},
             "above_human": ["D"], "at_human_level": False, "verdict": "not at human level"}
    return {"action": "wax", "agent": "random", "seed": 0, "objective": "human-level",
            "best_objective": 10.5, "human_objective": 2.5, "best_discrepancy": 0.07,
            "reference_discrepancy": 0.01, "ratio_to_reference": 7.0, "evaluations": 10, "budget": 10,
            "wall_time_s": 5.0, "history": [[5, 11.0], [10, 10.5]], "best_genome": [0.0, 0.1],
            "stop": {"max_evaluations": "10"}, "score": score, "features": ["x"], "joints": ["a"],
            "reference_sha256": "0" * 64, "config": {}, "provenance": {}, "format_version": 2}


def _npy(array) -> bytes:
    buffer = io.BytesIO()
    np.save(buffer, array)
    return buffer.getvalue()


@pytest.mark.parametrize("case, given, fragment", CASES, ids=[c[0] for c in CASES])
def test_a_bad_input_gets_a_clear_message(case, given, fragment, workdir, capsys):
    if callable(given):
        with pytest.raises((ValueError, TypeError, RuntimeError, OSError)) as caught:
            given()
        assert fragment in str(caught.value)
        return
    argv = [a.format(**workdir) for a in given]
    before = sorted(os.listdir("."))
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own usage errors
        code = exit_.code
    out, err = capsys.readouterr()
    assert code == 2, (out, err)
    assert "Traceback" not in err and out == ""
    message = err.strip().splitlines()[-1]
    assert message.startswith(f"cgda {argv[0]}: error: "), err
    assert fragment in message, message
    assert sorted(os.listdir(".")) == before  # nothing created: no output folder, no file


def test_the_table_covers_every_row_of_the_issue():
    """The issue's list of bad inputs, each with at least one row above."""
    rows = " | ".join(c[0] for c in CASES)
    for tried in ("resume an unset shell variable", "resume with other run flags", "pickled",
                  "truncated checkpoint", "ROTATE run.json", "CMA-ES run.json", "corrupt .npz",
                  "binary file", "Latin-1", "header-less CSV", "--out at an existing file",
                  "read-only", "1e6 s", "demos -n -1", "action=None", "step() before reset()",
                  "camera_noise", "duplicate features", "repeated --reference", "--workers 1000",
                  "complex .npz", "--interval 1e-300", "--n-intervals 10**12", "huge camera"):
        assert tried in rows, tried


def test_the_resume_refusal_leaves_the_checkpoint_untouched(workdir, capsys):
    before = open("run-mixed/checkpoint.npz", "rb").read()
    assert main(["execute", "--resume", "run-mixed"]) == 2
    assert open("run-mixed/checkpoint.npz", "rb").read() == before
    assert json.loads(open("run-mixed/run.json").read())["action"] == "rotate"


def test_a_finite_action_beyond_float32_steps_as_the_bound_does_not_as_inf():
    """1e308 is finite: it was cast to float32's inf and refused as non-finite."""
    env = _env(n_waypoints=2)
    env.reset(seed=0)
    far = env.step(np.full(env.action_space.shape, 1e308))
    env.reset(seed=0)
    bound = env.step(np.ones(env.action_space.shape))
    np.testing.assert_array_equal(far[0], bound[0])
    assert far[1] == bound[1]


@pytest.mark.slow
def test_an_unguarded_script_is_told_to_guard_its_entry_point(tmp_path):
    import subprocess
    import sys

    script = tmp_path / "unguarded.py"
    script.write_text("import numpy as np\nfrom cgda_gym.task.evaluation import TrajectoryEvaluator\n"
                      "evaluate = TrajectoryEvaluator({'action': 'wax', 'n_waypoints': 2}, workers=1, "
                      "backend='process')\nevaluate(np.zeros((2, evaluate.genome_size)))\n")
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600,
                          cwd=tmp_path)
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert "before finishing a first batch" in last and 'if __name__ == "__main__":' in last
    assert "the environment may crash" not in last


def test_a_bench_report_refuses_edited_job_results(tmp_path):
    """A job whose result.json was edited (a NaN, a wrong type, a missing
    measure) is reported as failed, naming the file and the field: it never
    enters the tables as a number, nor stops the report with a traceback."""
    from cgda_gym.app.bench.plan import Job
    from cgda_gym.app.report import collect

    result = _a_result()
    edits = {"nan": ({"best_discrepancy": float("nan")}, "best_discrepancy must be a finite number"),
             "negative": ({"wall_time_s": -1.0}, "wall_time_s is -1.0, below 0"),
             "zero": ({"ratio_to_reference": 0}, "ratio_to_reference is 0; it must be above 0"),
             "type": ({"evaluations": "10"}, "evaluations must be an integer"),
             "version": ({"format_version": 3}, "format_version 3"),
             "human": ({"score": {**result["score"], "human": 5}}, "score.human must be an object"),
             "stray": ({"score": {**result["score"], "stray_m": float("nan")}},
                       "score.stray_m must be a finite number"),
             "per-feature": ({"score": {**result["score"], "discrepancy_per_feature": {"x": "big"}}},
                             "score.discrepancy_per_feature['x'] must be a finite number"),
             "budget": ({"budget_stop": {"max_evals": 10, "evaluations": 9}},
                        "budget_stop must hold max_evals, evaluations and next_batch"),
             "batch": ({"budget_stop": {"max_evals": 10, "evaluations": 9, "next_batch": 1.5}},
                       "budget_stop.next_batch must be an integer, got 1.5")}
    jobs = []
    for name, (edit, _) in edits.items():
        folder = tmp_path / "jobs" / name
        folder.mkdir(parents=True)
        (folder / "result.json").write_text(json.dumps({**result, **edit}))
        jobs.append(Job(action="wax", agent="random", seed=0, config=RunConfig(out=str(folder))))
    records = collect(jobs, {})
    for record, (name, (_, fragment)) in zip(records, edits.items()):
        assert record["status"] == "failed", name
        assert f"{name}/result.json" in record["error"] and fragment in record["error"], record["error"]
        assert "best_discrepancy" not in record


def test_a_window_wider_than_any_series_is_no_band():
    """--window 10**20 overflowed the kernels' integers (a traceback): a radius
    at least as long as the series is the same as none."""
    from cgda_gym.core.dtw import discrepancy

    query, reference = np.array([[0.0], [1.0], [3.0]]), np.array([[0.0], [2.0]])
    assert discrepancy(query, reference, window=10 ** 20) == discrepancy(query, reference)


# ------------------------------------------------------------------ what is not a regular file
def _readers():
    from agents.checkpoint import read_checkpoint
    from cgda_gym.app.bench.config import load_config
    from cgda_gym.core.io import load_generalization, load_trajectory
    from cgda_gym.task.spec import ActionSpec
    from cgda_gym.world.robot import load_robot

    return {"demo.csv": load_trajectory, "demo.npz": load_trajectory, "gen.npz": load_generalization,
            "spec.toml": ActionSpec.load, "bench.toml": load_config, "robot.toml": load_robot,
            "checkpoint.npz": read_checkpoint}


SPECIAL = {"folder": "is a folder", "fifo": "is a FIFO", "loop": "Too many levels of symbolic links",
           "device": "is a device"}


@pytest.mark.parametrize("kind", sorted(SPECIAL))
@pytest.mark.parametrize("name", ["demo.csv", "demo.npz", "gen.npz", "spec.toml", "bench.toml", "robot.toml",
                                  "checkpoint.npz"])
def test_what_is_not_a_regular_file_is_named_and_never_opened(tmp_path, kind, name):
    """A folder, a FIFO (opening one blocks until a writer comes: a hang), a
    loop of symbolic links and a device (/dev/zero never ends) given where a
    file is read: each reader says what is there, at once, without opening it."""
    import os
    import signal

    path = tmp_path / name
    if kind == "folder":
        path.mkdir()
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "loop":
        path.symlink_to(path.name)
    else:
        path.symlink_to("/dev/zero")

    def hang(signum, frame):
        raise AssertionError(f"reading the {kind} {name} hangs")
    previous = signal.signal(signal.SIGALRM, hang)
    signal.alarm(10)
    try:
        with pytest.raises((ValueError, OSError)) as err:
            _readers()[name](path)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert str(path) in str(err.value) and SPECIAL[kind] in str(err.value), str(err.value)


def test_a_generalization_is_bounded_when_made_as_when_read(tmp_path):
    """generalize refuses K above what load_generalization reads, before the
    dense K x K solve (20,000 one-second intervals would take minutes and
    gigabytes); K at the limit is written and read back."""
    import numpy as np

    from cgda_gym import FeatureTrajectory, generalize, limits
    from cgda_gym.core.io import load_generalization, save_generalization

    def recording(samples, step):
        times = np.arange(float(samples)) * step
        return FeatureTrajectory(times, np.c_[np.sin(times / 100.0), np.cos(times / 100.0)], ("x", "y"))
    with pytest.raises(ValueError, match="K = 19,999 intervals, more than the 1,000 points"):
        generalize([recording(20_000, 1.0)])
    at_limit = generalize([recording(2_000, 10.0)], n_intervals=limits.MAX_REFERENCE_POINTS)
    assert len(load_generalization(save_generalization(at_limit, tmp_path / "g.npz")).points) == 1000


# ------------------------------------------------------------------ a hostile pass's findings (0.12)
@pytest.mark.parametrize("kwargs, match", [
    ({"variant": "blocked", "obstacle_cost": 1e308}, "obstacle_cost must be a finite number from 0 to 1e"),
    ({"sample_rate": True}, "sample_rate .* must be a finite number"),
    ({"sample_rate": "10"}, "sample_rate .* must be a finite number"),
    ({"timestep": True}, "timestep .* must be a finite number"),
    ({"tracked_body": 5}, "tracked_body must be a body's name"),
])
def test_environment_numbers_that_would_overflow_or_mean_nothing(kwargs, match):
    import gymnasium as gym

    with pytest.raises(ValueError, match=match):
        gym.make("CGDA-v0", action="move", **kwargs)


def test_a_vector_env_is_bounded_before_any_world_is_made():
    import gymnasium as gym

    from cgda_gym import limits

    with pytest.raises(ValueError, match="num_envs must be an integer from 1 to 1024"):
        gym.make_vec("CGDA-v0", num_envs=limits.MAX_VECTOR_ENVS + 1)


def test_numbers_a_reader_must_not_take_silently(tmp_path):
    import numpy as np

    from cgda_gym import FeatureTrajectory, Generalization
    from cgda_gym.core.io import load_generalization, load_trajectory

    (tmp_path / "sep.csv").write_text("time,x\n0,1\n1,1_000\n2,3\n")
    with pytest.raises(ValueError, match="line 3, column 1: '1_000' is not a number"):
        load_trajectory(tmp_path / "sep.csv")
    np.savez(tmp_path / "bool.npz", times=np.arange(3.0), values=np.array([True, False, True]))
    with pytest.raises(ValueError, match="'values' has dtype bool"):
        load_trajectory(tmp_path / "bool.npz")
    with pytest.raises(ValueError, match="a feature has no name"):
        FeatureTrajectory(np.arange(3.0), np.zeros((3, 1)), ("",))
    points, times = np.zeros((3, 1)), np.array([0.1, 0.5, 0.9])
    with pytest.raises(ValueError, match="duration must be a number of seconds of at least"):
        Generalization(points, times, 1e-300, ("x",))
    with pytest.raises(ValueError, match="n_demos"):
        Generalization(points, times, 3.0, ("x",), n_demos=-1)
    good = Generalization(points, times, 3.0, ("x",), n_demos=2).save(tmp_path / "g.npz")
    with np.load(good) as archive:
        arrays = dict(archive)
    np.savez(tmp_path / "half.npz", **{**arrays, "n_demos": np.array(2.5)})
    with pytest.raises(ValueError, match="'n_demos' has dtype float64, not integers"):
        load_generalization(tmp_path / "half.npz")


def test_a_zero_spread_is_no_yardstick():
    """Identical demonstrations record a spread of zero: dividing by it made
    ratios of 10^9 and a verdict; it is no yardstick."""
    import numpy as np

    from cgda_gym import FeatureTrajectory, Generalization
    from cgda_gym.task.judge import Judge

    ref = Generalization(np.zeros((3, 1)), [0.1, 0.5, 0.9], 3.0, ("x",), n_demos=2,
                         demo_discrepancies=np.zeros((2, 1)))
    tau = np.linspace(0.0, 1.0, 11)
    score = Judge(ref, ("x",), tau).score(FeatureTrajectory(tau, np.full(11, 0.5), ("x",)))
    assert score.yardstick is None and score.verdict().startswith("no yardstick")


def test_command_line_findings(tmp_path, capsys, monkeypatch):
    from cgda_gym.app.cli import main

    demo = tmp_path / "demo.npz"
    demo.write_bytes((Path(__file__).resolve().parent / "fuzz_corpus" / "demo.npz").read_bytes())
    # the same demonstration twice would count twice
    assert main(["generalize", str(demo), str(tmp_path / "." / "demo.npz"), "-o", str(tmp_path / "g.npz")]) == 2
    assert "given more than once" in capsys.readouterr().err
    # a plot that cannot be written leaves the generalization unwritten too
    assert main(["generalize", str(demo), "-o", str(tmp_path / "g.npz"), "--plot", "/proc/no/g.png"]) == 2
    assert "/proc/no/g.png: cannot be written" in capsys.readouterr().err and not (tmp_path / "g.npz").exists()
    # a header that would drive the terminal is shown escaped
    (tmp_path / "esc.csv").write_text("time,x\x1b[31mred\n0,1\n1,2\n2,3\n")
    (tmp_path / "esc2.csv").write_text("time,x\x1b[31mred\n0,1\n1,2.5\n2,3\n")
    assert main(["select", str(tmp_path / "esc.csv"), str(tmp_path / "esc2.csv")]) == 0
    assert "\x1b" not in capsys.readouterr().out
    # MuJoCo's refusal of MUJOCO_GL is the user's setting, not a bug of ours
    monkeypatch.setenv("MUJOCO_GL", "bogus")
    assert main(["variants"]) == 2
    assert "MUJOCO_GL='bogus' is not one MuJoCo takes" in capsys.readouterr().err
    monkeypatch.delenv("MUJOCO_GL")
    # a byte-order mark before a TOML file is no error
    spec = tmp_path / "bom.toml"
    spec.write_bytes(b"\xef\xbb\xbf" + (Path(__file__).resolve().parent / "fuzz_corpus" / "spec.toml").read_bytes())
    for other in ("generalization.npz", "demo.npz"):
        (tmp_path / other).write_bytes((Path(__file__).resolve().parent / "fuzz_corpus" / other).read_bytes())
    from cgda_gym.task.spec import ActionSpec
    assert ActionSpec.load(spec).name == "push"


def test_a_robot_model_that_includes_a_fifo_is_refused_not_read(tmp_path):
    import os

    import gymnasium as gym

    from cgda_gym.world.robot import RobotError
    from cgda_gym.world.scene import Scene

    os.mkfifo(tmp_path / "inc.fifo")
    source = Path(gym.__file__).parent / "envs" / "mujoco" / "assets" / "pusher_v5.xml"
    (tmp_path / "arm.xml").write_text(source.read_text().replace("<worldbody>", '<include file="inc.fifo"/><worldbody>', 1))
    pusher = (Path(__file__).resolve().parents[1] / "examples" / "robots" / "pusher.toml").read_text()
    (tmp_path / "r.toml").write_text(pusher.replace('package = "gymnasium"\n', "").replace(
        'file = "envs/mujoco/assets/pusher_v5.xml"', 'file = "arm.xml"'))
    with pytest.raises(RobotError, match="names 'inc.fifo' .*is a FIFO"):
        Scene(robot=tmp_path / "r.toml")
    # a cube texture names its six faces in attributes of their own (fileright=, ...): it hung MuJoCo
    os.mkfifo(tmp_path / "face.png")
    cube = '<asset><texture name="t" type="cube" fileright="face.png" fileleft="face.png"/></asset>'
    (tmp_path / "arm.xml").write_text(source.read_text().replace("<worldbody>", cube + "<worldbody>", 1))
    with pytest.raises(RobotError, match="names 'face.png' .*is a FIFO"):
        Scene(robot=tmp_path / "r.toml")


def test_a_sixth_passes_findings(tmp_path, capsys, monkeypatch):
    import subprocess
    import sys

    import cgda_gym
    from cgda_gym.core.io import load_trajectory

    corpus = Path(__file__).resolve().parent / "fuzz_corpus"
    demo = tmp_path / "demo.npz"
    demo.write_bytes((corpus / "demo.npz").read_bytes())
    other = tmp_path / "other.npz"
    other.write_bytes(demo.read_bytes())
    wax = load_trajectory(demo)
    # a header of names none of which is the time's: column 0 was taken as the time, silently
    (tmp_path / "zeit.csv").write_text("x,y,z,Zeit\n" + "".join(f"{0.1 * i},0,1,{i}\n" for i in range(5)))
    with pytest.raises(ValueError, match=r"names no time column \(one of time, t, timestamp\): give time_column"):
        load_trajectory(tmp_path / "zeit.csv")
    assert load_trajectory(tmp_path / "zeit.csv", time_column="Zeit").names == ("x", "y", "z")
    # saving a spec does not replace a file beside it that holds other data, unless told
    spec = cgda_gym.ActionSpec(name="lift", reference=cgda_gym.generalize([wax, wax], n_intervals=3),
                               held_out=wax, features=("x", "y", "z"))
    spec.save(tmp_path / "lift.toml")
    spec.save(tmp_path / "lift.toml")                 # the same files again: nothing lost
    (tmp_path / "lift-held-out.npz").write_text("precious")
    with pytest.raises(ValueError, match="would replace lift-held-out.npz beside it"):
        spec.save(tmp_path / "lift.toml")
    assert (tmp_path / "lift-held-out.npz").read_text() == "precious"
    assert not list(tmp_path.glob(".*writing*"))     # nothing half-written left
    spec.save(tmp_path / "lift.toml", overwrite=True)
    assert cgda_gym.ActionSpec.load(tmp_path / "lift.toml").human.names == ("x", "y", "z")
    # the process's settings: matplotlib's backend is not ours to break, an ASCII terminal gets escapes
    monkeypatch.setenv("MPLBACKEND", "nonsense")
    assert main(["generalize", str(demo), str(other), "-o", str(tmp_path / "g.npz"), "--n-intervals", "3",
                 "--plot", str(tmp_path / "g.png")]) == 0 and (tmp_path / "g.png").is_file()
    capsys.readouterr()
    env = {**os.environ, "PYTHONIOENCODING": "ascii", "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    done = subprocess.run([sys.executable, "-m", "cgda_gym", "recognize", "--reference", f"l\u00e9={demo},{other}",
                           "--n-intervals", "3", str(demo)], capture_output=True, text=True, env=env,
                          cwd=tmp_path, timeout=300)
    assert done.returncode == 0 and "l\\xe9" in done.stdout, done.stderr[-500:]
    # an OpenGL library that does not start is the machine's setting, said as such
    from cgda_gym.world import camera

    def no_gl(*args, **kwargs):
        raise OSError("libOSMesa.so: cannot open shared object file")

    monkeypatch.setattr(camera.mujoco, "Renderer", no_gl)
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert main(["demos", "--action", "wax", "-n", "1", "-o", str(tmp_path / "d"), "--backend", "opengl"]) == 2
    assert "OpenGL rendering did not start with MUJOCO_GL=osmesa (OSError" in capsys.readouterr().err


def test_ga_steps_are_bounded():
    import agents
    from agents import Problem

    for option, value in (("sigma", 1e308), ("stagnation", -1), ("mutation_probability", 2.0)):
        with pytest.raises(ValueError, match=f"ga: {option}"):
            agents.make("ga", Problem(dimension=4, seed=0), **{option: value})


def test_a_third_passes_findings(tmp_path, capsys):
    """Options that would be ignored, and labels that would drop an action."""
    from cgda_gym.app.cli import main

    demo = tmp_path / "demo.npz"
    demo.write_bytes((Path(__file__).resolve().parent / "fuzz_corpus" / "demo.npz").read_bytes())
    assert main(["generalize", str(demo), "-o", str(tmp_path / "g.npz"), "--n-intervals", "5",
                 "--interval", "0.5"]) == 2
    assert "--interval 0.5 and --n-intervals 5: give one" in capsys.readouterr().err
    assert main(["loo", "--features", "x"]) == 2
    assert "give --sensor too" in capsys.readouterr().err
    spec = tmp_path / "wax.toml"
    spec.write_bytes((Path(__file__).resolve().parent / "fuzz_corpus" / "spec.toml").read_bytes())
    assert main(["bench", "--actions", "wax", str(spec), "--agents", "cmaes", "--budget", "8", "--dry-run",
                 "--out", str(tmp_path / "b")]) == 2
    assert "would share the label 'wax'" in capsys.readouterr().err


def test_a_fourth_passes_findings(tmp_path, capsys):
    import numpy as np

    from cgda_gym import FeatureTrajectory, generalize
    from cgda_gym.app.cli import main
    from cgda_gym.core.io import load_trajectory

    np.savez(tmp_path / "few.npz", times=np.arange(3.0), values=np.zeros((3, 2)), names=np.array(["x", "y", "z"]))
    with pytest.raises(ValueError, match="3 names for 2 columns"):
        load_trajectory(tmp_path / "few.npz", columns=["x", "y", "z"])
    normal = FeatureTrajectory(np.arange(5.0), np.zeros((5, 1)), ("x",), source="normal")
    tiny = FeatureTrajectory(np.arange(5.0) * 1e-300, np.zeros((5, 1)), ("x",), source="tiny")
    with pytest.raises(ValueError, match="tiny: lasts .* less than a camera frame"):
        generalize([normal, tiny])
    for argv, expected in (
            (["execute", "--action", "wax", "--agent", "replay", "--init", "home", "--out", str(tmp_path / "r")],
             "--init home: replay plays the demonstration once"),
            (["execute", "--action", "wax", "--env", "n_waypoints=5", "--env", "n_waypoints=7",
              "--out", str(tmp_path / "r")], "--env n_waypoints is given twice"),
            (["bench", "--actions", "wax", "wax", "--agents", "cmaes", "--dry-run"], "--actions wax given more than once"),
            (["bench", "--actions", "wax", "--agents", "cmaes", "cmaes", "--dry-run"], "--agents cmaes given more than once")):
        assert main(argv) == 2
        assert expected in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_a_robots_home_outside_its_ranges_is_refused(tmp_path):
    from cgda_gym.world.robot import RobotError
    from cgda_gym.world.scene import Scene

    pusher = (Path(__file__).resolve().parents[1] / "examples" / "robots" / "pusher.toml").read_text()
    (tmp_path / "r.toml").write_text(pusher.replace("home = [0.0, 0.0,", "home = [99.0, 0.0,"))
    with pytest.raises(RobotError, match="home outside the joints' ranges .*r_shoulder_pan_joint = 99"):
        Scene(robot=tmp_path / "r.toml")


def test_a_bench_dry_run_refuses_a_budget_smaller_than_the_first_batch(tmp_path, capsys):
    # the run itself refuses it after set-up; the dry run, which times real
    # episodes of each job's agent, must say so before anything is planned as fine
    from cgda_gym.app.cli import main

    assert main(["bench", "--actions", "wax", "--agents", "cmaes", "--budget", "3", "--dry-run",
                 "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "budget of 3 evaluations is smaller than cmaes's first batch" in err
    assert not (tmp_path / "b").exists()


def test_a_fifth_passes_findings(tmp_path, capsys, monkeypatch):
    import json
    import os

    import numpy as np

    from cgda_gym import limits
    from cgda_gym.app.cli import main
    from cgda_gym.core.io import load_trajectory

    corpus = Path(__file__).resolve().parent / "fuzz_corpus"
    demo = tmp_path / "demo.npz"
    demo.write_bytes((corpus / "demo.npz").read_bytes())
    # the folder's record of cgda's files: a device or a folder is refused before anything is written
    for kind in ("device", "folder"):
        out = tmp_path / kind
        out.mkdir()
        if kind == "device":
            os.symlink("/dev/zero", out / ".cgda-written.json")
        else:
            (out / ".cgda-written.json").mkdir()
        assert main(["generalize", str(demo), "-o", str(out / "g.npz"), "--n-intervals", "3"]) == 2
        assert "is not a regular file (cgda's record" in capsys.readouterr().err
        assert sorted(p.name for p in out.iterdir()) == [".cgda-written.json"]
    # a Ray timeout beyond a day is refused where it enters (it overflowed the socket's clock)
    monkeypatch.setenv("CGDA_RAY_CONNECT_TIMEOUT_S", "1e10")
    with pytest.raises(ValueError, match="at most 86400"):
        limits.ray_connect_timeout_s()
    monkeypatch.delenv("CGDA_RAY_CONNECT_TIMEOUT_S")
    # a camera that never sees the object records nothing, rather than zeros
    assert main(["demos", "--action", "wax", "-n", "1", "-o", str(tmp_path / "tiny"), "--resolution", "2x2"]) == 2
    assert "does not see the object" in capsys.readouterr().err
    # recognize: generalization options with no demonstrations to generalize; a file twice in one reference
    assert main(["recognize", "--reference", "wax", "--features", "x,y,z", "--n-intervals", "3", str(demo)]) == 2
    assert "--n-intervals: for references given as demonstrations" in capsys.readouterr().err
    assert main(["recognize", "--reference", f"w={demo},{demo}", str(demo)]) == 2
    assert "given more than once" in capsys.readouterr().err
    # one demonstration in millimetres among metres is refused, naming it
    wax = load_trajectory(demo)
    cols = [wax.names.index(f) for f in ("x", "y", "z")]
    mm = tmp_path / "mm.csv"
    values = wax.values.copy()
    values[:, cols] *= 1000
    np.savetxt(mm, np.column_stack([wax.times, values]), delimiter=",", header=",".join(("time", *wax.names)),
               comments="")
    assert main(["generalize", str(demo), str(mm), "-o", str(tmp_path / "mixed.npz"), "--n-intervals", "3"]) == 2
    err = capsys.readouterr().err
    assert "mm.csv: x reaches" in err and "different units (millimetres among metres?)" in err
    # a spreadsheet's quoted header names the columns without their quotes
    quoted = tmp_path / "quoted.csv"
    quoted.write_text('"time","x","y","z"\n0,0.4,-0.2,1.0\n1,0.41,-0.2,1.0\n')
    assert load_trajectory(quoted).names == ("x", "y", "z")
    # a file name's newline is shown escaped
    odd = tmp_path / "odd\nname.csv"
    odd.write_text(quoted.read_text())
    assert "\n" not in load_trajectory(odd).source
    # a boolean action is no joint target
    import gymnasium as gym

    env = gym.make("CGDA-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="real numbers, got dtype bool"):
        env.step(np.ones(env.action_space.shape, dtype=bool))
    env.close()
    # replay can be benchmarked: the bench's checks give it the demonstration
    assert main(["bench", "--actions", "wax", "--agents", "replay", "--seeds", "0", "--budget", "5",
                 "--dry-run", "--out", str(tmp_path / "b")]) == 0
    capsys.readouterr()


def test_a_run_folder_is_checked_against_its_own_files(tmp_path, capsys):
    """A finished run's stored figures are shown only once its files back
    them: a result.json or score.json edited by hand, or a link in the folder
    (which a write would follow), is refused, naming the file."""
    import json
    import os
    import shutil

    from cgda_gym.app.cli import main

    run = tmp_path / "run"
    assert main(["execute", "--action", "wax", "--agent", "cmaes", "--max-evals", "16", "--out", str(run)]) == 0
    assert main(["execute", "--resume", str(run)]) == 0
    assert main(["score", str(run)]) == 0
    capsys.readouterr()

    def edited(name, change):
        copy = tmp_path / f"edited-{len(list(tmp_path.iterdir()))}"
        shutil.copytree(run, copy)
        data = json.loads((copy / name).read_text())
        change(data)
        (copy / name).write_text(json.dumps(data))
        return copy

    for name, change, command, message in (
            ("result.json", lambda r: r.update(best_objective=1e-4), "execute", "the checkpoint's best is"),
            ("result.json", lambda r: r.update(best_discrepancy=1e-9), "execute", "best_discrepancy 1e-09"),
            ("result.json", lambda r: r.update(best_genome=r["best_genome"][:3]), "execute", "best_genome"),
            ("score.json", lambda s: s.update(path_features=["x"]), "score", "the folder's files give")):
        folder = edited(name, change)
        argv = ["execute", "--resume", str(folder)] if command == "execute" else ["score", str(folder)]
        assert main(argv) == 2, (name, change)
        err = capsys.readouterr().err
        assert message in err and "disagree" in err, err
    linked = tmp_path / "linked"
    shutil.copytree(run, linked)
    (linked / "index.md").unlink()
    victim = tmp_path / "victim.md"
    os.symlink(victim, linked / "index.md")
    assert main(["execute", "--resume", str(linked), "--max-evals", "40"]) == 2
    assert "a symbolic link in the run folder" in capsys.readouterr().err
    assert not victim.exists()


def _demos(n=3):
    from cgda_gym import FeatureTrajectory

    t = np.linspace(0.0, 3.0, 31)
    return [FeatureTrajectory(t, np.column_stack([t * (1 + 0.1 * k), np.sin(t)]), ("x", "y"))
            for k in range(n)]


def test_generalize_refuses_options_it_would_read_wrong():
    """anchor_ends='no' anchored the ends, interval=True was 1 s, and interval
    beside n_intervals was dropped silently."""
    import cgda_gym

    demos = _demos()
    with pytest.raises(cgda_gym.UserError, match="anchor_ends must be True or False .*, got 'no'"):
        cgda_gym.generalize(demos, anchor_ends="no")
    with pytest.raises(cgda_gym.UserError, match="interval must be a positive number of seconds, got True"):
        cgda_gym.generalize(demos, interval=True)
    with pytest.raises(cgda_gym.UserError, match=r"interval 2.0 and n_intervals 4: give one \(drop interval"):
        cgda_gym.generalize(demos, interval=2.0, n_intervals=4)
    assert len(cgda_gym.generalize(demos, n_intervals=4).points) == 4
    assert len(cgda_gym.generalize(demos, interval=1.5).points) == 2


def test_load_refuses_columns_it_would_read_wrong(tmp_path):
    """time_column=1.5 and columns=True both read column 1: a column is an
    index (an integer) or a header name, in text and in .npz alike."""
    from cgda_gym import FeatureTrajectory, UserError

    demo = _demos(1)[0]
    text, archive = demo.save(tmp_path / "d.csv"), demo.save(tmp_path / "d.npz")
    for path, kwargs, argument in ((text, {"time_column": 1.5}, "time_column"),
                                   (text, {"columns": True}, "columns"),
                                   (text, {"columns": [1, 2.0]}, "columns"),
                                   (archive, {"columns": True}, "columns"),
                                   (archive, {"columns": 1.5}, "columns")):
        with pytest.raises(UserError, match=f"{path.name}: {argument} must be a column index "
                                            r"\(an integer\) or a header name \(a string\), got"):
            FeatureTrajectory.load(path, **kwargs)
    assert FeatureTrajectory.load(text, columns=2).names == ("y",)
    assert FeatureTrajectory.load(archive, columns=np.int64(1)).names == ("y",)


def test_a_trajectory_refuses_names_and_numbers_it_would_read_wrong(tmp_path):
    """'xyz' as names was three names, complex values lost their imaginary
    parts with a warning only, and a name holding a NUL or a newline was
    taken, then written to a file that no reader takes back."""
    from cgda_gym import FeatureTrajectory, TrajectoryError

    t, v = np.arange(3.0), np.zeros((3, 3))
    for names in ("xyz", b"xyz"):
        with pytest.raises(TrajectoryError, match="demo.csv: names must be a list of feature names"):
            FeatureTrajectory(t, v, names, source="demo.csv")
    with pytest.raises(TrajectoryError, match=r"demo.csv: values are complex numbers \(complex128\)"):
        FeatureTrajectory(t, v + 1j, source="demo.csv")
    with pytest.raises(TrajectoryError, match="trajectory: times are complex numbers"):
        FeatureTrajectory(t.astype(complex), v)
    for name in ("a\0b", "a\nb", "a\tb"):
        with pytest.raises(TrajectoryError, match=r"demo.csv: names: 'a\\(x00|n|t)b' holds a control character"):
            FeatureTrajectory(t, v[:, :1], [name], source="demo.csv")
    escaped = FeatureTrajectory(t, v[:, :1], ["x\x1b[31m"])   # kept, shown escaped (test_command_line_findings)
    assert FeatureTrajectory.load(escaped.save(tmp_path / "e.csv")).names == ("x\x1b[31m",)


def test_an_action_whose_gym_id_another_has_is_refused_whole(monkeypatch):
    """'my-act' and 'my_act' share CGDA-My-Act-v0, and 'Wax' the built-in
    CGDA-Wax-v0: the second is refused, and nothing of it registered."""
    import gymnasium as gym

    from cgda_gym import UserError, action_names, get_action, register_action
    from cgda_gym.task import registry

    # this test's actions leave the process's registry as it was (gymnasium's keeps its ids: a
    # second run of the suite in one process, as mutmut's, finds them registered for equal specs)
    monkeypatch.setattr(registry, "_ACTIONS", dict(registry._ACTIONS))
    wax = get_action("wax")
    first = register_action(wax.with_options(name="bad-inputs-act"))
    assert gym.spec(first.gym_id).kwargs["action"] == first
    for name, other, gym_id in (("bad_inputs_act", "bad-inputs-act", "CGDA-Bad-Inputs-Act-v0"),
                                ("Wax", "wax", "CGDA-Wax-v0")):
        with pytest.raises(UserError, match=f"action '{name}': its Gymnasium id {gym_id} is registered "
                                            f"already for the action '{other}'; name the action"):
            register_action(wax.with_options(name=name))
        assert name not in action_names()
    assert gym.spec("CGDA-Wax-v0").kwargs["action"] == "wax"
    assert register_action(wax) is wax and register_action(first) is first   # their own ids: no-ops
    assert register_action(wax.with_options(name="bad_inputs_act"), gym=False).name in action_names()


def test_a_json_file_naming_a_key_twice_is_refused(tmp_path):
    """json keeps the last of two equal keys silently; TOML refuses them, and
    so does every reader of a user's JSON file now, naming the file and key."""
    from cgda_gym import ActionSpec, UserError
    from cgda_gym.validation import parse_document

    spec = tmp_path / "push.json"
    spec.write_text('{"format_version": 1, "name": "push", "name": "pull"}')
    with pytest.raises(UserError, match=r"push.json: not valid JSON: the key 'name' appears twice in one "
                                        "object: keep one"):
        ActionSpec.load(spec)
    with pytest.raises(UserError, match="run.json: not valid JSON: the key 'b' appears twice"):
        parse_document('{"a": {"b": 1, "b": 2}}', "run.json")
    assert parse_document('{"a": {"b": 1}, "b": [{"b": 2}]}', "run.json") == {"a": {"b": 1}, "b": [{"b": 2}]}


def test_an_empty_list_option_is_refused_everywhere(tmp_path, capsys):
    """--features '' meant all columns to cgda loo and --joints '' the default
    joints to cgda spec (an unset shell variable), while cgda recognize refused
    it: every comma-separated list option refuses an empty item alike."""
    demos = [str(d.save(tmp_path / f"d{k}.csv")) for k, d in enumerate(_demos())]
    for argv, fragment in (
            (["loo", "--features", ""], "--features '': give the features to compare"),
            (["loo", "--sensor", "jr3", "--features", "x,"], "--features 'x,': give the features"),
            (["recognize", "--reference", "wax", demos[0], "--features", ""], "--features '': give the features"),
            (["spec", *demos, "-o", str(tmp_path / "s.toml"), "--joints", ""],
             "--joints '': give the arm joints to drive, separated by commas (e.g. --joints shoulder_pitch,"),
            (["generalize", *demos, "-o", str(tmp_path / "g.npz"), "--columns", ""],
             "--columns '': give the feature columns (indices or header names), separated by commas"),
            (["generalize", *demos, "-o", str(tmp_path / "g.npz"), "--columns", "1,,2"], "--columns '1,,2'")):
        assert main(argv) == 2, argv
        assert fragment in capsys.readouterr().err, argv
    assert not (tmp_path / "s.toml").exists() and not (tmp_path / "g.npz").exists()


def test_a_seventh_passes_api_findings():
    """The seventh hostile pass's API findings: a reset's options are refused,
    not ignored; a budget of no evaluations is refused; a family's prefix
    alone names no agent; an array of two integers is a resolution."""
    import gymnasium as gym

    import agents
    import cgda_gym

    env = gym.make("CGDA-v0", camera_resolution=np.array([80, 60]))
    assert env.unwrapped.settings.camera_resolution == (80, 60)
    env.reset(seed=0, options={})
    for options in ({"bogus": 1}, "x", {"qpos": [float("nan")] * 6}):
        with pytest.raises(cgda_gym.UserError, match="reset takes no options"):
            env.reset(seed=0, options=options)
    problem = agents.Problem(dimension=3)
    for budget in (0, -1, True, 2.5):
        with pytest.raises(cgda_gym.UserError, match=r"optimize: max_evals \(the evaluation budget\) must be an integer >= 1"):
            agents.optimize(agents.make("cmaes", problem), lambda x: (x ** 2).sum(1), max_evals=budget)
    for name in ("ng:", "optuna:"):
        with pytest.raises(KeyError, match=f"names no member of the {name} family"):
            agents.make(name, problem)
    with pytest.raises(cgda_gym.UserError, match="Problem.dimension must be an integer from 1 to 10000"):
        agents.Problem(dimension=10 ** 9)
    from cgda_gym.core.online import StreamingRecognizer, stream
    from cgda_gym.task.registry import get_action

    wax = get_action("wax").generalization
    for query in ("demos/wax-5.csv", b"q.csv", Path("q.csv")):
        with pytest.raises(cgda_gym.UserError) as info:
            cgda_gym.recognize(query, {"wax": wax})
        assert str(info.value) == (f"recognize: the query {query!r} is a path, not a trajectory: read it "
                                   "with FeatureTrajectory.load")
    with pytest.raises(cgda_gym.UserError) as info:
        cgda_gym.recognize(np.zeros((3, 3)), [("wax", wax)])
    assert str(info.value) == ("recognize: references must be a mapping of action names to "
                               "generalizations, got a list")
    t = np.linspace(0, 1, 5)
    xy = cgda_gym.FeatureTrajectory(t, np.zeros((5, 2)), ["x", "y"])
    xz = cgda_gym.FeatureTrajectory(t, np.zeros((5, 2)), ["x", "z"])
    with pytest.raises(cgda_gym.UserError) as info:
        cgda_gym.generalize([xy, xz])
    assert str(info.value) == "demos[1] has features ('x', 'z'), but demos[0] has ('x', 'y')"
    with pytest.raises(cgda_gym.UserError) as info:
        cgda_gym.generalize([xy, cgda_gym.FeatureTrajectory(t, np.zeros((5, 2)), ["x", "z"], source="b.csv")])
    assert str(info.value) == "demos[1] (b.csv) has features ('x', 'z'), but demos[0] has ('x', 'y')"
    with pytest.raises(cgda_gym.UserError) as info:
        stream("demos/wax-5.csv", StreamingRecognizer({"wax": wax}, rate=10.0, open_set=False))
    assert str(info.value) == ("stream: the query must be a FeatureTrajectory (FeatureTrajectory.load "
                               "reads a file), got a str")


def test_recognize_refuses_a_query_or_a_reference_in_other_units(tmp_path, capsys):
    """Millimetres recognized against metres got a label (D 919); any one
    unit is fine, the camera's millimetres too."""
    import cgda_gym
    from cgda_gym.app.cli import main
    from cgda_gym.task.registry import get_action

    g = get_action("wax").generalization
    times, values = np.linspace(0, g.duration, 30), g.g(np.linspace(0, 1, 30))
    for name in ("mm.csv", "mm2.csv"):
        cgda_gym.FeatureTrajectory(times, values * 1000, g.names).save(tmp_path / name)
    cgda_gym.FeatureTrajectory(times, values, g.names).save(tmp_path / "m.csv")
    assert main(["recognize", "--reference", "wax", "--reference", "move", str(tmp_path / "mm.csv")]) == 2
    assert "the queries and the references are in different units" in capsys.readouterr().err
    both = f"mm={tmp_path / 'mm.csv'},{tmp_path / 'mm2.csv'}"
    assert main(["recognize", "--reference", both, "--reference", "wax", str(tmp_path / "m.csv")]) == 2
    assert "--reference mm" in capsys.readouterr().err
    assert main(["recognize", "--reference", "wax", "--reference", "move", str(tmp_path / "m.csv")]) == 0


def test_an_eighth_passes_findings(tmp_path, capsys, monkeypatch):
    """The eighth hostile pass: a spec's --held-out is an input, never
    written over; a smaller recording beside a larger one, a seed given
    twice, a bench folder that is a file (in a dry run too), masked arrays,
    a non-bool gym flag, a file name too long to write, and a query whose
    warping would take minutes are refused, each naming what is wrong."""
    import gymnasium as gym

    import cgda_gym
    from cgda_gym import limits
    from cgda_gym.app.cli import main
    from cgda_gym.task.demos import record_demos
    from cgda_gym.task.registry import get_action

    demos = [str(d.save(tmp_path / f"{d.source}.csv")) for d in record_demos("wax", 4, 0)]
    assert main(["spec", *demos[:3], "-o", str(tmp_path / "s" / "w.toml")]) == 0
    held = tmp_path / "x" / "w-reference.npz"
    held.parent.mkdir()
    held.write_bytes((tmp_path / "s" / "w-held-out.npz").read_bytes())
    before = held.read_bytes()
    assert main(["spec", *demos[1:], "--held-out", str(held), "-o", str(tmp_path / "x" / "w.toml"),
                 "--overwrite"]) == 2
    assert "is one of the command's inputs" in capsys.readouterr().err and held.read_bytes() == before

    out = tmp_path / "m"
    assert main(["demos", "--action", "move", "-n", "3", "-o", str(out), "--resolution", "80x60"]) == 0
    assert main(["demos", "--action", "move", "-n", "1", "-o", str(out), "--resolution", "80x60"]) == 2
    assert "holds move-2.csv, move-3.csv beyond these 1" in capsys.readouterr().err
    assert main(["demos", "--action", "move", "-n", "1", "-o", str(out), "--resolution", "80x60",
                 "--overwrite"]) == 0
    assert sorted(p.name for p in out.glob("move-*.csv")) == ["move-1.csv"]
    assert main(["demo-recognition", "--seeds", "0", "0", "-n", "2"]) == 2
    assert "--seeds 0 given more than once" in capsys.readouterr().err
    (tmp_path / "notes.txt").write_text("mine\n")
    assert main(["bench", "--actions", "wax", "--agents", "cmaes", "--out", str(tmp_path / "notes.txt"),
                 "--dry-run"]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err

    t = np.linspace(0, 1, 5)
    with pytest.raises(cgda_gym.TrajectoryError, match=r"values are a masked array; give plain values \(drop the masked samples, or fill them\)$"):
        cgda_gym.FeatureTrajectory(t, np.ma.masked_array(np.zeros((5, 1)), mask=True), ["x"])
    env = gym.make("CGDA-v0", n_waypoints=2)
    env.reset(seed=0)
    with pytest.raises(cgda_gym.UserError, match="action is a masked array"):
        env.step(np.ma.masked_array(np.zeros(3), mask=True))
    with pytest.raises(cgda_gym.UserError, match="register_action: gym must be True or False"):
        cgda_gym.register_action(get_action("wax").with_options(name="wax2", demonstrator=None), gym="yes")

    long = tmp_path / ("a" * 240 + ".npz")
    assert main(["generalize", *demos, "-o", str(long)]) == 2
    assert "a file name of 244 bytes; cgda writes names of at most" in capsys.readouterr().err
    with pytest.raises(cgda_gym.UserError, match="a file name of 244 bytes"):
        cgda_gym.FeatureTrajectory(t, np.zeros((5, 1)), ["x"]).save(long)
    assert not list(tmp_path.glob("a*"))

    monkeypatch.setattr(limits, "MAX_DTW_CELLS", 1000)
    assert main(["recognize", "--reference", "wax", "--reference", "move", demos[0]]) == 2
    assert "warping cells, more than the 1e+03 of cgda_gym.limits.MAX_DTW_CELLS" in capsys.readouterr().err


def test_a_ninth_passes_findings(tmp_path, capsys):
    """The ninth hostile pass: a robot file's scene is one of cgda's scene
    files by name, never a path; a demonstration in milliseconds among
    seconds, datetimes as times and a checkpoint not named .npz are refused."""
    import cgda_gym
    from cgda_gym.app.cli import main
    from cgda_gym.task.demos import record_demos
    from cgda_gym.world.robot import RobotError, load_robot

    for scene in ("../../../../etc/passwd", "/tmp/x.xml", "robots", "teo_arm.xml"):
        robot = tmp_path / "r.toml"
        robot.write_text(f'format_version = 1\nname = "r"\n[model]\nscene = "{scene}"\n')
        with pytest.raises(RobotError, match="is not one of cgda's scene files"):
            load_robot(robot)
    demos = record_demos("move", 3, 0)
    ms = cgda_gym.FeatureTrajectory(demos[0].times * 1000, demos[0].values, demos[0].names, source="ms")
    files = [str(d.save(tmp_path / f"{d.source}.csv")) for d in [ms, *demos[1:]]]
    assert main(["generalize", *files, "-o", str(tmp_path / "g.npz"), "--n-intervals", "5"]) == 2
    assert "ms.csv: lasts" in capsys.readouterr().err
    slow = cgda_gym.FeatureTrajectory(demos[1].times * 200, demos[1].values, demos[1].names)
    slow.save(tmp_path / "slow.csv")
    assert main(["generalize", *files[1:], str(tmp_path / "slow.csv"), "-o", str(tmp_path / "g.npz")]) == 2
    assert "times are in different units (milliseconds among seconds?)" in capsys.readouterr().err
    for unit in ("datetime64[ms]", "timedelta64[ms]"):
        with pytest.raises(cgda_gym.TrajectoryError) as info:
            cgda_gym.FeatureTrajectory((np.arange(21) * 100).astype(unit), np.zeros((21, 1)), ["x"])
        assert str(info.value) == (f"trajectory: times are {unit} (dates or durations); give seconds, "
                                   "e.g. (t - t[0]) / np.timedelta64(1, 's')")
    import agents

    with pytest.raises(cgda_gym.UserError, match="a checkpoint is an .npz archive"):
        agents.optimize(agents.make("random", agents.Problem(dimension=3, seed=0)), lambda x: (x ** 2).sum(1),
                        max_evals=40, checkpoint=tmp_path / "c.csv")
    assert not (tmp_path / "c.csv").exists()
