"""``cgda bench``: configs and presets, job folders, a real bench interrupted
(SIGINT, as Ctrl-C sends it) and resumed with finished jobs skipped, one job
failing on purpose while the others go on, changed settings refused, the
report's files and keys, the normalized score, the dry run's estimate, and
the shipped rl_zoo3 hyperparameters training for real."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from small_runs import as_a_terminal_starts_it

from cgda_gym.app import bench
from cgda_gym.task.judge import EXECUTION_OBJECTIVE
from cgda_gym.app.bench import BenchConfig, BenchError, parse_agent, plan, safe_name
from cgda_gym.app.report import normalized_scores

REPO = Path(__file__).resolve().parents[1]
#: a small bench: two agents that work, one that rejects its option, two seeds, 4-waypoint episodes
CONFIG = """\
description = "test bench"
init = "home"   # from home: random search is the floor of the normalized scores
seeds = [0, 1]
budget = 30
jobs = 2
[env]
n_waypoints = 4
[actions]
wax = {}
[agents]
random = {}
cmaes = { population = 6 }
broken = { agent = "ga", episodes = 5 }   # fails at run time: 5 < its first batch of 20
"""


def test_agents_on_the_command_line_and_safe_folder_names():
    assert parse_agent("ng:NGOpt") == ("ng:NGOpt", {})
    assert parse_agent("ga:population=10,mutation=uniform") == (
        "ga:population=10,mutation=uniform", {"agent": "ga", "population": 10, "mutation": "uniform"})
    assert parse_agent("ng:PSO:budget=500") == ("ng:PSO:budget=500", {"agent": "ng:PSO", "budget": 500})
    with pytest.raises(BenchError, match="expected NAME"):
        parse_agent("ga:=3")
    assert safe_name("wax-ng:NGOpt-0") == "wax-ng_NGOpt-0"
    assert safe_name("a/b\\c*?<>|") == "a_b_c_____"


def test_presets_plan_the_jobs_they_describe():
    assert set(bench.preset_names()) >= {"smoke", "paper", "rl"}
    smoke = plan(bench.preset("smoke"))
    assert len(smoke) == 2 * 3 * 2 and {j.config.env["n_waypoints"] for j in smoke} == {4}
    paper = plan(bench.preset("paper"))
    assert len(paper) == 4 * 6 * 5 and {j.config.max_evals for j in paper} == {3000}
    by_agent = {j.agent: j.config for j in paper if j.action == "wax"}
    assert by_agent["ga-lab"].agent == "ga" and by_agent["ga-lab"].agent_options == {
        "population": 10, "init": "uniform", "crossover": "arithmetic", "mutation": "uniform",
        "mutation_probability": 0.7, "stagnation": 10, "restarts": 0}
    # the budget reaches the agents through the run's problem (max_evals), not as an option
    assert by_agent["ng:NGOpt"].agent_options == {} and by_agent["ng:NGOpt"].max_evals == 3000
    assert by_agent["ga"].env == {"objective": EXECUTION_OBJECTIVE, "features": ["x", "y", "z"]}
    assert all(Path(j.config.out).name.isascii() and ":" not in Path(j.config.out).name for j in paper)
    rl = {(j.action, j.agent): j.config.max_evals for j in plan(bench.preset("rl"))}
    assert rl[("wax", "ppo")] == 200_000 // 10 and rl[("move", "sac")] == 100_000 // 10


def test_bad_configs_say_what_is_wrong(tmp_path):
    with pytest.raises(BenchError, match="no bench preset named 'nope'; available: paper, rl, robustness, smoke"):
        bench.preset("nope")
    with pytest.raises(BenchError, match="agent 'x': no agent named 'x'"):
        plan(BenchConfig(actions={"wax": {"action": "wax", "env": {}}},
                         agents={"x": {"agent": "x", "options": {}, "episodes": None, "steps": None}}))
    with pytest.raises(BenchError, match="never stops by itself: give the bench a budget"):
        plan(BenchConfig(actions={"wax": {"action": "wax", "env": {}}},
                         agents={"random": {"agent": "random", "options": {}, "episodes": None,
                                            "steps": None}}))
    path = tmp_path / "bad.toml"
    path.write_text("seeds = [0, 0]\n[actions]\nwax = {}\n[agents]\nga = {}\n")
    with pytest.raises(BenchError, match=r"bad.toml: seeds are repeated: \[0, 0\]"):
        bench.load_config(path)
    path.write_text("bugdet = 3\n")
    with pytest.raises(BenchError, match=r"unknown settings \['bugdet'\]"):
        bench.load_config(path)
    # an action's spec file beside the config is found from any working folder; one that is not there
    # is, as before 0.14, looked for from the working folder
    (tmp_path / "lift.toml").write_text("")
    path.write_text('[actions]\nlift = { action = "lift.toml" }\nelse = { action = "away.toml" }\n'
                    "[agents]\nga = {}\n")
    actions = bench.load_config(path).actions
    assert actions["lift"]["action"] == str(tmp_path / "lift.toml") and actions["else"]["action"] == "away.toml"


def test_the_normalized_score_is_zero_at_random_and_one_at_human_level():
    def record(agent, seed, d):
        return {"action": "wax", "agent": agent, "seed": seed, "status": "done", "best_discrepancy": d,
                "human_discrepancy": 0.1, "history": [(1, d)]}
    records = [record("random", 0, 1.0), record("random", 1, 0.9), record("ga", 0, 0.55),
               record("ga", 1, 0.1), record("ga", 2, 0.1)]  # ga seed 2: random's median, 0.95
    scores, actions, _ = normalized_scores(records)
    assert actions == ["wax"]
    assert scores["random"].tolist() == [[0.0], [0.0]]
    assert scores["ga"][:, 0] == pytest.approx([0.5, 1.0, 1.0])


def _bench(args):
    return [sys.executable, "-m", "cgda_gym.app.bench", *args]


@pytest.mark.slow
def test_a_bench_interrupted_resumes_skips_what_finished_and_survives_a_failing_job(tmp_path):
    config, out = tmp_path / "bench.toml", tmp_path / "out"
    config.write_text(CONFIG)
    command = _bench(["--config", str(config), "--out", str(out)])
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=as_a_terminal_starts_it, cwd=tmp_path)
    deadline = time.time() + 120
    while time.time() < deadline and not list(out.glob("jobs/*/result.json")):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C: the whole process group
    first, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, first
    assert "interrupted; run the same command again to resume" in first
    finished = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("jobs/*/result.json")}
    assert 1 <= len(finished) < 6

    again = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert again.returncode == 1, again.stdout + again.stderr  # one job failed
    assert f"{len(finished)} finished before, {6 - len(finished)} to run" in again.stdout
    for name, mtime in finished.items():  # skipped, not run again
        assert (out / "jobs" / name / "result.json").stat().st_mtime_ns == mtime

    summary = json.loads((out / "summary.json").read_text())
    status = {(j["agent"], j["seed"]): j["status"] for j in summary["jobs"]}
    assert status == {("random", 0): "done", ("random", 1): "done", ("cmaes", 0): "done",
                      ("cmaes", 1): "done", ("broken", 0): "failed", ("broken", 1): "failed"}
    broken = [j for j in summary["jobs"] if j["agent"] == "broken"]
    assert all("smaller than ga's first batch" in j["error"] for j in broken)
    assert "smaller than ga's first batch" in (out / "jobs" / "wax-broken-0" / "error.txt").read_text()
    rows = {r["agent"]: r for r in summary["table"]}
    assert rows["broken"]["finished"] == 0
    for key in ("best_discrepancy", "ratio_to_human", "episodes_to_human", "reached_human",
                "wall_time_s", "episodes_per_s"):
        assert key in rows["cmaes"], key
    assert rows["cmaes"]["best_discrepancy"]["n"] == 2
    assert rows["cmaes"]["best_discrepancy"]["q25"] <= rows["cmaes"]["best_discrepancy"]["median"]
    aggregate = summary["aggregate"]
    assert aggregate["actions"] == ["wax"]
    assert aggregate["iqm"]["random"]["value"] == 0.0
    low, high = aggregate["iqm"]["cmaes"]["low"], aggregate["iqm"]["cmaes"]["high"]
    assert low <= aggregate["iqm"]["cmaes"]["value"] <= high
    assert "random,cmaes" in aggregate["probability_of_improvement"]
    assert set(summary["plots"]) == {"convergence.png", "ecdf.png", "ecdf-human-level.png", "profiles.png"}
    assert all((out / p).stat().st_size > 10_000 for p in summary["plots"])
    text = (out / "summary.md").read_text()
    assert "| wax | cmaes |" in text and "Failed jobs" in text and "Human-normalized score" in text
    # the objective optimized (cgda execute's default) beside the paper's D, as a ratio to the human's
    assert f"| path error | human's | {EXECUTION_OBJECTIVE}, ratio to human's |" in text
    assert "## The score, measure by measure" in text and "| wax | cmaes |" in text
    cmaes = [j for j in summary["jobs"] if j["agent"] == "cmaes"]
    assert all(j["objective"] == EXECUTION_OBJECTIVE and j["human_objective"] > 0
               for j in cmaes)
    assert rows["cmaes"]["objective_ratio_to_human"]["median"] > 0

    # the same folder with other settings is refused before anything runs
    config.write_text(CONFIG.replace("budget = 30", "budget = 40"))
    refused = subprocess.run(command, capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert refused.returncode == 2
    assert "ran before with other settings" in refused.stderr
    assert "max_evals was 30, is now 40" in refused.stderr


def test_a_dry_run_prints_the_jobs_and_an_estimate(tmp_path, capsys):
    config = BenchConfig(actions={"wax": {"action": "wax", "env": {}}},
                         agents={"random": {"agent": "random", "options": {}, "episodes": None, "steps": None}},
                         seeds=(0, 1), budget=1000, env={"n_waypoints": 4})
    figures = bench.dry_run(config, tmp_path)
    printed = capsys.readouterr().out
    assert "wax-random-0" in printed and "wax-random-1" in printed and "estimate:" in printed
    probe = figures["probes"]["wax / random"]
    assert 0 < probe["per_episode_s"] < 5
    assert figures["total_s"] == pytest.approx(sum(r["seconds"] for r in figures["jobs"]))
    assert figures["jobs"][0]["seconds"] > 1000 * probe["per_episode_s"]
    assert not list(tmp_path.iterdir())  # nothing run, nothing written


@pytest.mark.slow
def test_the_shipped_rl_zoo_hyperparameters_train_with_tensorboard_logs(tmp_path):
    pytest.importorskip("rl_zoo3")
    pytest.importorskip("tensorboard")
    import yaml

    from cgda_gym.app.rl_zoo import ALGORITHMS, conf_file

    for algorithm in ALGORITHMS:
        entries = yaml.safe_load(conf_file(algorithm).read_text())
        assert {"CGDA-Wax-v0", "CGDA-Move-v0", "CGDA-Rotate-v0", "CGDA-Paint-v0"} <= set(entries)
        assert all({"n_envs", "n_timesteps", "policy", "normalize"} <= set(e) for e in entries.values())
    done = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "CGDA-Wax-v0",
                           "--gym-packages", "cgda_gym", "--conf-file", str(conf_file("ppo")), "-n", "200",
                           "--seed", "0", "--tensorboard-log", str(tmp_path / "tb"),
                           "-f", str(tmp_path / "logs")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert list((tmp_path / "tb" / "CGDA-Wax-v0").glob("PPO_1/events.out.tfevents.*"))
    assert list((tmp_path / "logs" / "ppo").glob("CGDA-Wax-v0_1/CGDA-Wax-v0.zip"))


def test_the_report_counts_the_runs_above_the_human_on_each_measure():
    from cgda_gym.app.report_statistics import _measures

    runs = [{"ratios": {"D": 0.5, "D[x]": 0.4, "D[y]": 0.6, "path error": 0.3, "stray": s},
             "at_human_level": s <= 1, "stray_m": 0.005 * s} for s in (0.8, 1.5, 2.0, 0.9, 17.0)]
    runs[1]["ratios"]["D[y]"] = 1.2
    runs[1]["at_human_level"] = False
    measures = _measures(runs)
    assert measures["at_human_level"] == "2/5"
    assert measures["above_human"] == ["stray (3 of 5)", "D[y] (1 of 5)"]
    assert measures["measure_ratios"]["stray"]["median"] == pytest.approx(1.5)
    assert measures["worst_feature"] == "D[y]"
    assert measures["stray_m"]["median"] == pytest.approx(0.0075)


def test_a_job_whose_actions_reference_changed_since_it_ran_is_changed_not_done(tmp_path):
    """A bench skips a finished job only if its inputs are those it ran on:
    a reference replaced since is named, as cgda execute names it."""
    from cgda_gym.app.bench.plan import Job, job_state
    from cgda_gym.app.config import RunConfig
    from cgda_gym.app.run import run
    from cgda_gym.task.registry import get_action

    spec = get_action("wax").with_options(name="mywax", demonstrator=None).save(tmp_path / "mywax.toml")
    config = RunConfig(action=str(spec), agent="random", seed=0, max_evals=20, env={"n_waypoints": 2},
                       out=str(tmp_path / "job"))
    job = Job("mywax", "random", 0, config)
    assert job_state(job) == ("new", "")
    run(config, progress=False)
    assert job_state(job) == ("done", "")
    move = get_action("move").generalization
    move.save(tmp_path / "mywax-reference.npz")
    state, detail = job_state(job)
    assert state == "changed" and "since it ran the reference" in detail and "mywax-reference.npz" in detail
