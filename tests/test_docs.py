"""The documentation runs as written: every ```python block of README.md and
docs/, the README's shell blocks (the cheap commands, at small budgets) and the
examples/ scripts, each in a fresh subprocess whose working folder is an empty
temporary one; and the docs' generators work on what the repository holds."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [ROOT / "README.md"] + sorted(p for p in DOCS.rglob("*.md")
                                      if not {"_build", "generated"} & set(p.relative_to(DOCS).parts))
#: Every evaluation budget in a command is cut to this (two CMA-ES asks of 14).
SMALL_BUDGET = 28
#: README commands the tests leave out: long runs, or what other tests cover
#: (tests/test_bench.py, tests/test_real_data.py, tests/test_cli.py).
EXPENSIVE = ("make ", "pip ", "cgda bench", "cgda demo-recognition", "cgda loo")
TIMEOUT_S = 900


def _blocks(path: Path, language: str) -> list[tuple[int, str]]:
    """(line, code) of each fenced block in ``language``."""
    text = path.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start()) + 1, m.group(1))
            for m in re.finditer(rf"^```{language}\n(.*?)^```\s*$", text, re.S | re.M)]


def _env() -> dict:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _run(argv, cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run(argv, cwd=cwd, env=_env(), capture_output=True, text=True,
                          timeout=TIMEOUT_S, **kwargs)
    assert done.returncode == 0, f"{argv} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
    return done


def _small(command: str) -> str:
    """``command`` with its budgets scaled down, SMALL_BUDGET per 300 (the
    cheat sheet's budget), so that a budget extended to a larger one stays larger."""
    return re.sub(r"--max-evals (\d+)",
                  lambda m: f"--max-evals {max(SMALL_BUDGET, SMALL_BUDGET * int(m.group(1)) // 300)}", command)


PYTHON_BLOCKS = [pytest.param(path, line, code, id=f"{path.relative_to(ROOT)}:{line}")
                 for path in PAGES for line, code in _blocks(path, "python")]


@pytest.mark.slow
@pytest.mark.parametrize("path, line, code", PYTHON_BLOCKS)
def test_a_python_block_runs_as_written_in_an_empty_folder(path, line, code, tmp_path):
    (tmp_path / "block.py").write_text(code, encoding="utf-8")
    _run([sys.executable, "block.py"], tmp_path)


def _section(text: str, heading: str) -> str:
    start = text.index(heading)
    end = text.find("\n## ", start + 1)
    return text[start:end if end >= 0 else None]


def _shell_lines(block: str) -> list[str]:
    return [line for line in block.splitlines()
            if line.strip() and not line.startswith("#") and not line.startswith(EXPENSIVE)]


@pytest.mark.slow
def test_the_readme_cheat_sheet_runs_in_order(tmp_path):
    """Each cheap line of the cheat sheet, in one folder, in order (later lines
    use what earlier ones wrote), with small budgets."""
    section = _section((ROOT / "README.md").read_text(encoding="utf-8"), "## Command-line cheat sheet")
    (block,) = re.findall(r"```sh\n(.*?)```", section, re.S)
    lines = _shell_lines(block)
    assert len(lines) >= 6, lines
    for line in lines:
        _run(["bash", "-euo", "pipefail", "-c", _small(line)], tmp_path)


@pytest.mark.slow
def test_your_own_action_runs_as_the_readme_says(tmp_path):
    """The README's own-action section: its Python block, then its commands."""
    section = _section((ROOT / "README.md").read_text(encoding="utf-8"),
                       "## Your own action, from your own demonstrations")
    (code,) = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(code.strip().splitlines()) <= 25
    (tmp_path / "own.py").write_text(code, encoding="utf-8")
    _run([sys.executable, "own.py"], tmp_path)
    (commands,) = re.findall(r"```sh\n(.*?)```", section, re.S)
    outputs = [_run(["bash", "-euo", "pipefail", "-c", _small(line)], tmp_path).stdout
               for line in _shell_lines(commands)]
    assert (tmp_path / "runs" / "lift-cmaes-0" / "result.json").is_file()
    assert "lift-4.csv: lift" in outputs[-1]


EXAMPLES = {  # script -> the arguments that keep it small
    "own_action.py": ["--evals", str(SMALL_BUDGET), "--out", "lift"],
    "sb3_train.py": ["--steps", "64"],
    "custom_agent.py": ["--evals", "32"],
}


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(EXAMPLES))
def test_an_example_runs_at_a_small_size(script, tmp_path):
    _run([sys.executable, str(ROOT / "examples" / script), *EXAMPLES[script]], tmp_path)


def test_every_example_script_is_run_by_these_tests():
    assert sorted(p.name for p in (ROOT / "examples").glob("*.py")) == sorted(EXAMPLES)


def test_the_example_bench_config_plans_its_jobs():
    from cgda_gym.app.bench import load_config, plan

    bench = load_config(ROOT / "examples" / "bench.toml")
    jobs = plan(bench, out="unused")
    assert len(jobs) == len(bench.actions) * len(bench.agents) * len(bench.seeds)


@pytest.mark.slow
def test_the_example_bench_config_runs_at_a_small_size(tmp_path):
    _run(["cgda", "bench", "--config", str(ROOT / "examples" / "bench.toml"), "--budget", "20",
          "--seeds", "0", "--actions", "wax", "--out", "bench"], tmp_path)
    assert (tmp_path / "bench" / "summary.md").is_file()


def test_the_readme_is_short_and_keeps_the_two_quickstart_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    assert "make run" in text and "make test" in text
    for image in re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text):
        assert (ROOT / image).is_file(), image


def test_the_generators_cover_every_action_result_and_bad_input(tmp_path):
    sys.path.insert(0, str(DOCS / "_scripts"))
    try:
        import gen_bad_inputs
        import gen_environments
        import gen_results
    finally:
        sys.path.remove(str(DOCS / "_scripts"))
    from cgda_gym.task.actions import BUILTIN

    assert gen_environments.main(tmp_path) == ["cgda-v0"] + [spec.name for spec in BUILTIN]
    pages = gen_results.main(tmp_path)
    assert {p for p in pages if not p.startswith("measurement-")} == \
        {p.stem for p in (ROOT / "benchmarks" / "results").glob("*.md")}
    for page in pages:
        head = (tmp_path / "results" / f"{page}.md").read_text(encoding="utf-8")[:2000]
        for field in ("| command |", "| commit |", "| machine |", "| date |"):
            assert field in head, (page, field)
    sys.path.insert(0, str(ROOT / "tests"))
    import test_bad_inputs

    cases = sum(len(rows) for _, _, rows in gen_bad_inputs.cases(test_bad_inputs))
    assert gen_bad_inputs.main(tmp_path) == cases >= len(test_bad_inputs.CASES)


def test_the_citation_file_names_this_version_and_the_paper():
    import cgda_gym

    text = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert f'version: "{cgda_gym.__version__}"' in text
    assert 'doi: "10.1109/ICRA.2014.6907405"' in text and "preferred-citation:" in text
