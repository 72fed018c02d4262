"""docs/extending.md, "Adding an algorithm", as written: the example package in examples/my_algorithm is
installed, and from a directory outside the repository ``algo=myq`` trains, evaluates and resumes
through the commands a user types; an entry point that does not load is one line naming it."""

import os
import re
import shutil
import subprocess
import sys

import pytest
from conftest import REPO, read_summary

EXAMPLE = REPO / "examples" / "my_algorithm"
TINY_MYQ = ["total_frames=512", "env.num_envs=2", "algo.frames_per_batch=64", "algo.warmup_frames=128",
            "algo.batch_size=32", "algo.eps_anneal_frames=256", "eval.episodes=2", "eval.interval_frames=256",
            "checkpoint.interval_frames=256", "eval.video=false", "progress=off"]


def _outside(site, cwd, module, *args):
    """``python -m module args`` in ``cwd``, with ``site`` as the installed packages' directory and
    neither the repository nor tests/ on the path (deeprl itself is installed in the interpreter)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(site), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """examples/my_algorithm installed as ``pip install`` installs it, into a directory of its own (the
    test's interpreter stays as it was); returns (that directory, a working directory outside the repository)."""
    root = tmp_path_factory.mktemp("plugin")
    shutil.copytree(EXAMPLE, root / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "build"))
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                           "--target", str(root / "site"), str(root / "src")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    (root / "work").mkdir()
    return root / "site", root / "work"


def test_the_docs_show_the_example_as_it_is():
    text = (REPO / "docs" / "extending.md").read_text()
    section = text[text.index("## Adding an algorithm"):text.index("## Adding an environment")]
    source = (EXAMPLE / "myq.py").read_text() + (EXAMPLE / "pyproject.toml").read_text()
    blocks = re.findall(r"^( *)```(?:python|toml)\n(.*?)^\1```", section, flags=re.S | re.M)
    assert len(blocks) == 4
    for indent, block in blocks:  # each snippet is the example's own lines (less the list item's indentation)
        assert "".join(line.removeprefix(indent) for line in block.splitlines(keepends=True)) in source, block
    assert "pip install -e examples/my_algorithm" in section and "python -m deeprl.train algo=myq" in section


@pytest.mark.slow
def test_an_installed_algorithm_trains_evaluates_and_resumes_from_outside_the_repository(installed):
    site, work = installed
    proc = _outside(site, work, "deeprl.train", "algo=myq", *TINY_MYQ)
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = (work / "runs" / "myq-cartpole").iterdir()  # the default layout, in the working directory
    summary = read_summary(run_dir)
    # 16 updates a batch from the warm-up's end on: batches 2 to 8
    assert (summary["algo"], summary["frames"], summary["updates"]) == ("myq", 512, 16 * 7)
    assert "eps_anneal_frames: 256" in (run_dir / "config.yaml").read_text()
    evaluated = _outside(site, work, "deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert evaluated.returncode == 0, evaluated.stderr
    resumed = _outside(site, work, "deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    assert read_summary(run_dir)["frames"] == 768
    refused = _outside(site, work, "deeprl.train", "algo=myq", "env=pendulum")  # its actions, before anything is built
    assert refused.returncode == 2
    assert refused.stderr.startswith("deeprl: error: env: myq needs discrete actions; pendulum's are continuous: use ")


def test_without_the_package_the_algorithm_is_unknown_and_a_broken_entry_point_is_one_line(tmp_path):
    site = tmp_path / "site"
    dist = site / "broken-0.1.dist-info"  # an installed package whose entry point's module is gone
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: broken\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[deeprl.algorithms]\nbroken_q = no_such_module:BrokenQ\n")
    proc = _outside(site, tmp_path, "deeprl.train", "algo=broken_q")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr == ("deeprl: error: algo: the deeprl.algorithms entry point broken_q = 'no_such_module:BrokenQ' "
                           "does not load (ModuleNotFoundError: No module named 'no_such_module')\n")
    assert list(tmp_path.iterdir()) == [site]  # nothing written
    proc = _outside(site, tmp_path, "deeprl.train", "algo=myq", "--cfg", "job")  # the others still answer
    assert proc.returncode == 2 and proc.stderr.startswith("deeprl: error: algo: unknown algo 'myq'; allowed: a2c, active_adp, adp")


def test_an_entry_point_whose_import_exits_stops_only_the_commands_that_name_it(tmp_path):
    site = tmp_path / "site"
    dist = site / "exits-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: exits\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[deeprl.algorithms]\nexits_q = exits_on_import:ExitsQ\n")
    (site / "exits_on_import.py").write_text("raise SystemExit(7)\n")
    proc = _outside(site, tmp_path, "deeprl.train", "algo=dqn", "--cfg", "job")  # every command loads the entry points
    assert proc.returncode == 0 and "algo:" in proc.stdout, proc.stderr
    proc = _outside(site, tmp_path, "deeprl.train", "algo=exits_q")
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl: error: algo: the deeprl.algorithms entry point exits_q = 'exits_on_import:ExitsQ' "
                           "does not load (SystemExit: 7)\n")


ENV_MODULE = '''"""A package's own env: its builder and its keys, registered with deeprl as the module imports."""
from dataclasses import dataclass

from deeprl.config.envs import env
from deeprl.config.keys import FLOAT, INT, Rule, key


def build(num_envs, device, max_episode_steps, length):
    from deeprl.envs.gym_env import build as gym_build

    return gym_build(num_envs, device, None, "corridor_env:make", {"length": length}, None, "sync", max_episode_steps, False)


def make(length):
    import user_envs_copy

    return user_envs_copy.Corridor(length)


@env("corridor_env:build", "discrete")
@dataclass
class CorridorKeys:
    name: str = key("corridor", Rule("str"), "the env")
    num_envs: int = key(2, INT(1), "copies")
    max_episode_steps: int = key(20, INT(1), "truncation")
    solved_return: float = key(0.7, FLOAT(), "the best return")
    length: int = key(4, INT(1), "cells to the end")
'''


def test_an_installed_packages_env_trains_with_its_own_keys_and_a_broken_one_is_one_line(tmp_path):
    """An installed package declares its env under the deeprl.envs entry points: env=corridor composes
    from its keys (env.length) and trains; a second package's entry point that does not load is one
    line when named, and stops nothing else."""
    site = tmp_path / "site"
    for name, entry in (("corridor", "corridor = corridor_env:CorridorKeys"), ("broken", "gone = no_such_module:Keys")):
        dist = site / f"{name}-0.1.dist-info"
        dist.mkdir(parents=True)
        (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
        (dist / "entry_points.txt").write_text(f"[deeprl.envs]\n{entry}\n")
    (site / "corridor_env.py").write_text(ENV_MODULE)
    shutil.copy(REPO / "tests" / "user_envs.py", site / "user_envs_copy.py")
    run_dir = tmp_path / "run"
    proc = _outside(site, tmp_path, "deeprl.train", "algo=ppo", "env=corridor", "env.length=3", "total_frames=256",
                    "algo.frames_per_batch=64", "algo.minibatch_size=32", "eval.episodes=2", "logger=none",
                    "eval.interval_frames=128", "checkpoint.interval_frames=128", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    assert "length: 3" in (run_dir / "config.yaml").read_text() and read_summary(run_dir)["frames"] == 256
    proc = _outside(site, tmp_path, "deeprl.train", "algo=ppo", "env=gone")
    assert (proc.returncode, proc.stderr) == (2, "deeprl: error: env: the deeprl.envs entry point gone = "
                                                 "'no_such_module:Keys' does not load (ModuleNotFoundError: No module "
                                                 "named 'no_such_module')\n")
