"""Every ``python -m deeprl.*`` command the README shows does what the README says, from a directory
outside the repository (``examples`` importable, as from the repository root):

* ``deeprl.train``: composed and validated as its run would be, with ``--cfg job`` (which prints the
  config and trains nothing; a sweep's every value is validated, and its first run's config shown);
  a command the README shows refused (``$ command`` then its ``deeprl: error:`` line) prints that line;
* ``deeprl.evaluate`` runs, on a run made at the README's example path; ``deeprl.tune`` checks its
  keys and its search space; ``deeprl.bench`` parses its arguments; ``deeprl.compare`` reaches its
  directories (a missing one is its own one-line refusal, not a usage error).

Commands with placeholders (``<dir>``, ``...``) are not commands as written and are left out; the
examples' scripts are run by tests/test_examples_learn.py, ``deeprl.references`` (minutes of random
play) and the benchmarks by hand."""

import re
import shlex

import pytest
from conftest import REPO, run_cli

README = (REPO / "README.md").read_text()
RUN_DIR = "runs/dqn-cartpole/2026-12-13_09-00-00-s0"  # the README's example run directory
TINY_RUN = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.warmup_frames=64",
            "algo.batch_size=16", "algo.updates_per_batch=1", "eval.episodes=2", "eval.video=false", "progress=off"]
# Commands that need what another test sets up: that test runs them
RUN_ELSEWHERE = {"python -m deeprl.train algo=myq": "tests/test_plugins.py (the example package installed)"}
# Refusals the README describes in prose: the command, the start of its one line
REFUSED_IN_PROSE = {
    "python -m deeprl.train -m hydra/sweeper=optuna": "deeprl: error: hydra/sweeper: Hydra's Optuna sweeper pins optuna<3",
}


def _commands() -> dict[str, str | None]:
    """Each command the README shows, with the error line it shows after it (None: it runs)."""
    found: dict[str, str | None] = {}
    for block in re.findall(r"^ *```[a-z]*\n(.*?)^ *```", README, flags=re.S | re.M):
        lines = [line.strip() for line in block.splitlines()]
        for i, line in enumerate(lines):
            command = re.split(r"\s{2,}#", line.removeprefix("$ "))[0].strip()
            if command.startswith("python -m deeprl."):
                after = lines[i + 1] if i + 1 < len(lines) else ""
                found.setdefault(command, after if line.startswith("$ ") and after.startswith("deeprl: error:") else None)
    for span in re.findall(r"`(python -m deeprl\.[^`]*)`", README):
        span = " ".join(span.split())  # a span the prose wraps over two lines
        found.setdefault(span, REFUSED_IN_PROSE.get(span))
    return {c: e for c, e in found.items() if not re.search(r"<|\.\.\.|…", c) and c not in RUN_ELSEWHERE}


COMMANDS = _commands()


def _by_module(module: str) -> list[str]:
    return [c for c in COMMANDS if c.split()[2] == f"deeprl.{module}"]


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A directory outside the repository holding the run the README's resume and evaluate commands name."""
    work = tmp_path_factory.mktemp("readme")
    proc = run_cli("deeprl.train", *TINY_RUN, f"hydra.run.dir={RUN_DIR}", cwd=work)
    assert proc.returncode == 0, proc.stderr
    return work


def test_the_readme_shows_the_commands_this_test_checks():
    assert len(_by_module("train")) >= 40 and _by_module("evaluate") and _by_module("tune") and _by_module("bench")
    refused = [c for c, e in COMMANDS.items() if e]
    assert "python -m deeprl.train algo.lr=-1" in refused and len(refused) >= 5


@pytest.mark.parametrize("command", _by_module("train"))
def test_a_train_command_composes_or_is_refused_as_the_readme_says(command, workdir):
    import torch

    args = shlex.split(command)[3:]
    refusal = COMMANDS[command]
    if "device=cuda" in args and not torch.cuda.is_available():
        refusal = "deeprl: error: device: expected cpu or auto on this machine"
    proc = run_cli("deeprl.train", *args, *([] if refusal else ["--cfg", "job"]), cwd=workdir)
    if refusal:
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert proc.stderr.startswith(refusal.removesuffix("...").rstrip()), proc.stderr
    else:
        assert proc.returncode == 0, proc.stderr
        assert "algo:" in proc.stdout and "env:" in proc.stdout  # the composed config


@pytest.mark.parametrize("command", _by_module("evaluate"))
def test_an_evaluate_command_runs(command, workdir):
    proc = run_cli("deeprl.evaluate", *shlex.split(command)[3:], cwd=workdir)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("command", _by_module("tune"))
def test_a_tune_command_s_keys_and_space_check(command):
    from deeprl.train import resolve_config
    from deeprl.tune import SWEEP_DIR, check_space, load_space, split_arguments

    settings, overrides = split_arguments(shlex.split(command)[3:])
    cfg = resolve_config(overrides)
    path = SWEEP_DIR / f"{cfg.algo.name}-{cfg.env.name}.yaml"
    check_space(load_space(path), overrides, path)
    assert settings["trials"] >= 1


@pytest.mark.parametrize("command", _by_module("bench"))
def test_a_bench_command_parses(command):
    from deeprl.bench import parse_arguments

    parse_arguments(shlex.split(command)[3:])  # argparse exits 2 on an argument it does not take


@pytest.mark.parametrize("command", _by_module("compare"))
def test_a_compare_command_reaches_its_directories(command, tmp_path):
    proc = run_cli("deeprl.compare", *shlex.split(command)[3:], cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr  # nothing to compare here: one line
    assert proc.stderr.startswith(("deeprl.compare: error: directories: ", "deeprl.compare: error: --latest: ")), proc.stderr


def test_the_config_group_table_names_every_env_and_algorithm():
    from deeprl.algos import algorithms
    from deeprl.config.envs import COURSE_ENVS, ENV_KEYS

    table = README[README.index("| group | options | module |"):]
    table = table[:table.index("\n\n")]
    envs = table[table.index("| `env` |"):table.index("| `network` |")]
    assert [name for name in [*ENV_KEYS, *COURSE_ENVS] if f"`{name}`" not in envs] == []
    algos = table[table.index("| `algo` |"):table.index("| `env` |")]
    assert [name for name in algorithms() if f"`{name}`" not in algos] == []
