"""The evaluation backends (serial, thread, process, ray): the same D bit for
bit, workers that die mid-batch replaced, workers that go with their parent
and stay quiet at Ctrl-C, and bounded worker counts. The Ray tests start a
real single-node cluster on loopback with ``ray start``, as a user would."""

import json
import logging
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from small_runs import as_a_terminal_starts_it

import agents
from cgda_gym.task.backends import usable_cores
from cgda_gym.task.evaluation import TrajectoryEvaluator

#: small episodes (4 waypoints, 12 genes), so each test takes seconds
ENV = {"action": "wax", "n_waypoints": 4}
ROOT = Path(__file__).resolve().parents[1]
#: how long a process may take to go once it should: a guard against a hang,
#: not a timing goal (on a loaded 2-core machine, 10 s was too short)
GONE_WITHIN_S = 60.0
#: the test cluster's node address: loopback, but not 127.0.0.1, which Ray
#: replaces by the machine's network address
RAY_NODE_IP = "127.0.0.2"
RAY_CPUS = 2
RAY_START_TIMEOUT_S = 90.0


def genomes(n, seed=0):
    return np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 12))


@pytest.fixture(scope="module")
def serial():
    with TrajectoryEvaluator(ENV) as evaluate:
        yield evaluate


@pytest.fixture(scope="module")
def processes():
    """Two worker processes, shared by the tests (their start-up is the cost)."""
    with TrajectoryEvaluator(ENV, workers=2, backend="process") as evaluate:
        yield evaluate


def alive(pid: int) -> bool:
    """The process exists and is not a zombie (an exited process not yet reaped)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def wait_gone(pids, timeout=GONE_WITHIN_S) -> list[int]:
    """The pids still alive after ``timeout`` seconds (empty once all are gone)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and any(alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if alive(p)]


def run_script(body: str) -> subprocess.Popen:
    """A Python child in its own session (a terminal's process group of its own)."""
    script = textwrap.dedent(body)
    return subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=as_a_terminal_starts_it)


# ------------------------------------------------------------ same values
def test_serial_thread_and_process_agree_bit_for_bit(serial, processes):
    batch = genomes(7)  # 7 over 2 workers: chunks of 3 and 4
    expected = serial(batch)
    assert np.isfinite(expected).all() and len(set(expected)) == 7
    threads = [TrajectoryEvaluator(ENV, workers=w, backend="thread") for w in (1, 2)]
    try:
        for evaluate in (*threads, processes):
            name = f"{evaluate.backend_name} x{evaluate.workers}"
            np.testing.assert_array_equal(evaluate(batch), expected, err_msg=name)
            # the workers keep their environments between batches; a batch of
            # one is played here
            np.testing.assert_array_equal(evaluate(batch[::-1]), expected[::-1], err_msg=name)
            np.testing.assert_array_equal(evaluate(batch[2]), expected[2:3], err_msg=name)
            assert evaluate.evaluations == 15
            assert evaluate(np.zeros((0, 12))).shape == (0,)
    finally:
        for evaluate in threads:
            evaluate.close()


# ------------------------------------------------------------ dead workers
def test_a_worker_process_killed_mid_batch_is_replaced(serial, processes, caplog):
    batch = genomes(200, seed=1)   # 100 episodes a worker, about a second: the kill at 0.1 s lands inside
    expected = serial(batch)
    evaluate = processes
    for _ in range(10):   # both workers up (the pool starts one only when none is idle)
        evaluate(genomes(8))
        if len(evaluate.backend.worker_pids()) == 2:
            break
    before = evaluate.backend.worker_pids()
    assert len(before) == 2
    killer = threading.Timer(0.1, os.kill, (before[0], signal.SIGKILL))
    with caplog.at_level(logging.WARNING, logger="cgda_gym.evaluation"):
        killer.start()
        values = evaluate(batch)
    killer.join()
    np.testing.assert_array_equal(values, expected)
    assert any("worker process died" in r.getMessage() for r in caplog.records)
    after = evaluate.backend.worker_pids()
    assert len(after) == 2 and before[0] not in after
    np.testing.assert_array_equal(evaluate(batch[:4]), expected[:4])  # and it goes on


def test_workers_exit_when_their_parent_is_killed():
    parent = run_script(f"""
        import json, sys, time
        from cgda_gym.task.evaluation import TrajectoryEvaluator
        if __name__ == "__main__":
            evaluate = TrajectoryEvaluator({ENV!r}, workers=2, backend="process")
            evaluate([[0.0] * 12, [0.1] * 12])
            print(json.dumps(evaluate.backend.worker_pids()), flush=True)
            time.sleep(120)
        """)
    try:
        pids = json.loads(parent.stdout.readline() or "[]")
        assert len(pids) == 2 and all(alive(p) for p in pids), parent.stderr.read()
        parent.kill()
        parent.wait()
        assert wait_gone(pids) == [], "worker processes outlived their SIGKILLed parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


@pytest.mark.parametrize("when", ["between batches", "mid-batch"])
def test_ctrl_c_stops_the_workers_without_their_tracebacks(when):
    """Ctrl-C between two batches (the agent's turn: the workers wait for
    work) or while the workers play a batch."""
    wait = "time.sleep(60)" if when == "between batches" else "while True: evaluate(batch)"
    child = run_script(f"""
        import time
        from cgda_gym.task.evaluation import TrajectoryEvaluator
        if __name__ == "__main__":
            try:
                with TrajectoryEvaluator({ENV!r}, workers=2, backend="process") as evaluate:
                    batch = [[0.0] * 12] * 40
                    evaluate(batch[:4])
                    print(*evaluate.backend.worker_pids(), flush=True)
                    {wait}
            except KeyboardInterrupt:
                print("interrupted", flush=True)
        """)
    try:
        pids = [int(p) for p in child.stdout.readline().split()]
        assert len(pids) == 2, child.stderr.read()
        time.sleep(0.3)
        os.killpg(child.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
        out, err = child.communicate(timeout=GONE_WITHIN_S)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
    assert out.strip() == "interrupted"
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert wait_gone(pids) == []


# ------------------------------------------------------------ bounds
def test_workers_are_bounded_by_the_usable_cores():
    cores = usable_cores()
    assert cores == len(os.sched_getaffinity(0))
    for backend in ("process", "thread"):
        with pytest.raises(ValueError, match=rf"workers={cores + 1} is more than the {cores} "
                                             rf"usable cores of this machine: use at most {cores}"):
            TrajectoryEvaluator(ENV, workers=cores + 1, backend=backend)
    with pytest.raises(ValueError, match="serial backend evaluates with 1 worker"):
        TrajectoryEvaluator(ENV, workers=2, backend="serial")
    with pytest.raises(ValueError, match="ray_address is for the ray backend"):
        TrajectoryEvaluator(ENV, backend="process", ray_address="127.0.0.1:6379")
    with pytest.raises(ValueError, match="backend must be one of"):
        TrajectoryEvaluator(ENV, backend="dask")


# ------------------------------------------------------------ ray
def _free_port() -> int:
    with socket.socket() as s:
        s.bind((RAY_NODE_IP, 0))
        return s.getsockname()[1]


def _ray_executable() -> str:
    beside = Path(sys.executable).with_name("ray")
    return str(beside) if beside.exists() else shutil.which("ray")


def _processes_under(folder: str) -> list[int]:
    """Pids of the processes whose command line names ``folder`` (our cluster's)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                if folder in (entry / "cmdline").read_bytes().decode(errors="replace"):
                    pids.append(int(entry.name))
            except OSError:
                pass
    return pids


@pytest.fixture(scope="module")
def ray_cluster():
    """A real single-node Ray cluster on loopback (``ray start --head``) with
    its own port, folder and token; its address. Stopped at the end, also when
    a test fails: ``ray start --block`` stops its cluster on SIGTERM (``ray
    stop --force`` would stop every Ray on the machine, others' too)."""
    try:
        import ray
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("ray is not installed: pip install -e '.[ray]'")
    folder = tempfile.mkdtemp(prefix="cgda-ray-")  # short: Ray's socket paths have a limit
    token = Path(folder, "token")
    token.write_text(secrets.token_hex(32))
    token.chmod(0o600)
    port = _free_port()
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token), "RAY_USAGE_STATS_ENABLED": "0"}
    env.pop("RAY_ADDRESS", None)
    log = open(Path(folder, "head.log"), "w")
    head = subprocess.Popen(
        [_ray_executable(), "start", "--head", f"--node-ip-address={RAY_NODE_IP}", f"--port={port}",
         f"--num-cpus={RAY_CPUS}", "--include-dashboard=false", "--disable-usage-stats",
         f"--temp-dir={folder}", "--block"],
        env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    patch = pytest.MonkeyPatch()
    try:
        deadline = time.monotonic() + RAY_START_TIMEOUT_S
        while "Ray runtime started" not in Path(folder, "head.log").read_text():
            assert head.poll() is None and time.monotonic() < deadline, \
                "ray start failed:\n" + Path(folder, "head.log").read_text()
            time.sleep(0.2)
        patch.setenv("RAY_AUTH_TOKEN_PATH", str(token))  # the driver's token, as on a cluster
        patch.setenv("RAY_USAGE_STATS_ENABLED", "0")
        patch.delenv("RAY_ADDRESS", raising=False)
        yield f"{RAY_NODE_IP}:{port}"
    finally:
        if ray.is_initialized():
            ray.shutdown()
        patch.undo()
        head.terminate()
        try:
            head.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(head.pid, signal.SIGKILL)
            head.wait()
        for pid in _processes_under(folder):  # anything of our cluster still there
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        log.close()
        shutil.rmtree(folder, ignore_errors=True)


class KillDuring:
    """An evaluate() that SIGKILLs one worker ``delay`` seconds into its
    ``call``-th batch (the test's view of a node losing a process)."""

    def __init__(self, evaluate, call: int, delay: float):
        self.evaluate, self.call, self.delay, self.calls = evaluate, call, delay, 0
        self.killed = None

    def __call__(self, candidates):
        self.calls += 1
        if self.calls == self.call:
            self.killed = self.evaluate.backend.worker_pids()[0]
            threading.Timer(self.delay, os.kill, (self.killed, signal.SIGKILL)).start()
        return self.evaluate(candidates)


def optimize(name, evaluator, evaluate=None, batch=None):
    """The result of a short run of agent ``name`` on ``evaluator``'s problem,
    its candidates evaluated by ``evaluate`` (default: the evaluator)."""
    problem = agents.Problem(dimension=evaluator.genome_size, seed=0, x0=evaluator.home_genome,
                             batch=batch)
    return agents.optimize(agents.make(name, problem), evaluate or evaluator, max_evals=60).agent.result


def listening(address: str) -> bool:
    host, port = address.rsplit(":", 1)
    with socket.socket() as s:
        return s.connect_ex((host, int(port))) == 0


def test_ray_cluster_runs_ga_and_cmaes_like_serial_through_a_dead_actor(ray_cluster, serial, caplog):
    import ray

    with pytest.raises(ValueError, match=rf"workers=3 is more than the {RAY_CPUS} CPUs of the Ray "
                                         rf"cluster at {ray_cluster}: use at most {RAY_CPUS}"):
        TrajectoryEvaluator(ENV, workers=RAY_CPUS + 1, backend="ray", ray_address=ray_cluster)
    assert not ray.is_initialized()
    expected = {"ga": optimize("ga", serial, batch=4), "cmaes": optimize("cmaes", serial)}
    batch = genomes(7)
    with TrajectoryEvaluator(ENV, workers=RAY_CPUS, ray_address=ray_cluster) as evaluate:
        assert evaluate.backend_name == "ray"
        np.testing.assert_array_equal(evaluate(batch), serial(batch))
        # GA's first ask is its population of 20, 10 episodes per actor: kill one inside it
        killing = KillDuring(evaluate, call=1, delay=0.05)
        with caplog.at_level(logging.WARNING, logger="cgda_gym.evaluation"):
            got = {"ga": optimize("ga", evaluate, killing, batch=4), "cmaes": optimize("cmaes", evaluate)}
        assert killing.killed is not None and wait_gone([killing.killed]) == []
        assert killing.killed not in evaluate.backend.worker_pids()
        assert any("Ray actor" in r.getMessage() and "died" in r.getMessage() for r in caplog.records)
        for name in ("ga", "cmaes"):
            assert got[name].evaluations == expected[name].evaluations >= 50
            assert got[name].value == expected[name].value, name
            np.testing.assert_array_equal(got[name].genome, expected[name].genome)
            assert got[name].history == expected[name].history
    assert not ray.is_initialized()  # disconnected; the cluster goes on
    assert listening(ray_cluster)


@pytest.mark.slow
def test_a_local_ray_is_started_and_stopped_for_the_run(ray_cluster, serial):
    """Without an address (and no RAY_ADDRESS) the backend starts its own Ray
    (on loopback) and stops it at close; the cluster fixture only provides the
    token environment here."""
    import ray

    batch = genomes(3, seed=2)
    with TrajectoryEvaluator(ENV, workers=1, backend="ray") as evaluate:
        assert ray.is_initialized()
        assert ray.get_runtime_context().gcs_address != ray_cluster  # its own Ray
        assert [node["NodeManagerAddress"] for node in ray.nodes()] == [RAY_NODE_IP]  # loopback
        np.testing.assert_array_equal(evaluate(batch), serial(batch))
    assert not ray.is_initialized()


def test_genomes_are_evaluated_sparse_and_agents_learn_from_dense_rewards():
    """The evaluating environments compute the objective once, at the episode's end
    (reward_mode="sparse"), and return it exactly; make_env, which the RL agents train
    on, keeps CGDA-v0's dense rewards unless the env kwargs say otherwise."""
    from cgda_gym.task.evaluation import rollout

    kwargs = {"action": "rotate", "objective": "human-level+excess"}
    with TrajectoryEvaluator(kwargs) as evaluate:
        assert evaluate.env.reward_mode == "sparse"
        dense = evaluate.make_env()
        assert dense.reward_mode == "dense"
        genome = np.random.default_rng(0).uniform(-0.5, 0.5, evaluate.genome_size)
        value = evaluate.evaluate(np.stack([genome, genome]))
        summed, info = rollout(dense, genome)
        assert value[0] == value[1] == info["objective"]   # exactly the final objective
        assert abs(summed - value[0]) < 1e-9 * value[0]   # the dense return sums the steps' changes
    with TrajectoryEvaluator({**kwargs, "reward_mode": "dense"}) as evaluate:
        assert evaluate.env.reward_mode == evaluate.make_env().reward_mode == "dense"
