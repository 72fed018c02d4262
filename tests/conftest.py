import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

# absl's logging (imported by rliable, the compare extra) binds its stderr handler to whatever
# sys.stderr is when it is imported: under pytest, a capture file. Hydra's logging set-up
# (logging.config.dictConfig, in the tests that compose in this process) closes every existing
# handler, and absl's handler closes its stream unless it is the process's own stderr; so it gets
# the process's stderr, which it leaves open.
try:
    import absl.logging

    absl.logging.get_absl_handler().python_handler.stream = sys.__stderr__
except ImportError:
    pass

# The module that tells whether each extra of pyproject.toml a test needs is installed
EXTRA_MODULES = {
    "atari": "ale_py", "envpool": "envpool", "mujoco": "mujoco", "compare": "rliable", "wandb": "wandb", "mlflow": "mlflow",
    "tune": "optuna", "ray": "ray", "joblib": "hydra_plugins.hydra_joblib_launcher",
    "ray-launcher": "hydra_plugins.hydra_ray_launcher", "submitit": "hydra_plugins.hydra_submitit_launcher",
    "bench": "stable_baselines3", "export": "onnxruntime", "docs": "sphinx", "box2d": "Box2D", "minigrid": "minigrid",
}


def installed(extra: str) -> bool:
    try:
        return importlib.util.find_spec(EXTRA_MODULES[extra]) is not None
    except ModuleNotFoundError:  # a dotted name whose parent package is missing
        return False


def _skip_reason(extras: list[str]) -> str:
    return f'needs the {", ".join(extras)} extra: pip install -e ".[{",".join(extras)}]"'


def needs(*extras: str) -> pytest.MarkDecorator:
    """Skip, naming the extras to install, unless each of ``extras`` is installed."""
    missing = [extra for extra in extras if not installed(extra)]
    return pytest.mark.skipif(bool(missing), reason=_skip_reason(missing))


def require(extra: str):
    """The module that tells ``extra`` is installed, imported; without it the test (or, at a module's
    top, the module) skips, naming the extra."""
    return pytest.importorskip(EXTRA_MODULES[extra], reason=_skip_reason([extra]))


# A budget that exercises every part of a DQN run (warm-up, updates, eval, checkpoint) in seconds.
TINY = [
    "total_frames=512",
    "env.num_envs=2",
    "algo.frames_per_batch=64",
    "algo.warmup_frames=128",
    "algo.batch_size=32",
    "algo.updates_per_batch=2",
    "algo.eps_anneal_frames=256",
    "eval.episodes=2",
    "eval.interval_frames=256",
    "checkpoint.interval_frames=256",
    "eval.stop_on_solve=false",
    "progress=lines",
]


def tiny_with(*overrides: str, base: list[str] = TINY) -> list[str]:
    """``base`` with ``overrides`` in place of its values of the same keys (the CLI refuses a key given twice)."""
    keys = {o.split("=", 1)[0] for o in overrides}
    return [o for o in base if o.split("=", 1)[0] not in keys] + list(overrides)


def assert_solves(algo: str, env: str, seed: int, where: Path) -> dict:
    """``algo`` on ``env`` with its tuned config (``configs/tuned/<algo>-<env>.yaml``) reaches the env's
    solved return, confirmed, and its final evaluation holds it; returns the run's summary."""
    run = where / algo
    proc = run_cli("deeprl.train", f"algo={algo}", f"env={env}", f"seed={seed}", "eval.video=false", f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run)
    assert summary["solve_frames"] is not None and summary["eval_return_mean"] >= summary["solved_return"], summary
    return summary


def run_cli(module: str, *args: str, cwd: Path = REPO) -> subprocess.CompletedProcess:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    return subprocess.run(
        [sys.executable, "-m", module, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300
    )


def read_summary(run_dir: Path) -> dict:
    return json.loads((Path(run_dir) / "summary.json").read_text())


def scalars(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(Path(run_dir) / "tb"), size_guidance={"scalars": 0, "tensors": 0})
    acc.Reload()
    return {tag: [(e.step, e.value) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


@pytest.fixture(scope="session")
def checkpointed_dqn(tmp_path_factory) -> Path:
    """A finished TINY DQN run on CartPole, no logger or videos, with checkpoints at 256 and 512
    frames: copy it (:func:`copy_run`) before changing it."""
    import deeprl

    run_dir = tmp_path_factory.mktemp("checkpointed") / "run"
    deeprl.learn("dqn", overrides=[*TINY, "logger=none", "eval.video=false"], run_dir=run_dir)
    return run_dir


def copy_run(run_dir: Path, where: Path) -> Path:
    """A copy of ``run_dir`` at ``where/run`` (its lock file left behind)."""
    import shutil

    copy = where / "run"
    shutil.copytree(run_dir, copy, ignore=shutil.ignore_patterns("run.lock"))
    return copy


@pytest.fixture
def tiny():
    return list(TINY)


def kill_a_worker_at_the_first_checkpoint(run_dir: Path, worker_pids, *args: str) -> str:
    """Start a long CartPole training run in ``run_dir`` (``args`` choose its workers), SIGKILL the
    first of ``worker_pids(run)`` once a checkpoint exists, and check the run stopped the way a dead
    worker stops it: exit status 5, one ``deeprl:`` line, no traceback, no summary. Returns that line."""
    import signal
    import time

    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    run = subprocess.Popen(
        [sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}", "env=cartpole_gym", *args,
         "total_frames=1000000", "checkpoint.interval_frames=512", "eval.video=false", "progress=lines"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not list((run_dir / "checkpoints").glob("checkpoint-*")) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert list((run_dir / "checkpoints").glob("checkpoint-*")), "no checkpoint within 120 s"
        os.kill(worker_pids(run)[0], signal.SIGKILL)
        _, stderr = run.communicate(timeout=120)
    finally:
        run.kill()
    assert run.returncode == 5, stderr
    lines = [line for line in stderr.splitlines() if line.startswith("deeprl:")]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert not (run_dir / "summary.json").exists()
    return lines[0]


def resume_past_the_last_checkpoint(run_dir: Path, frames: int = 512) -> None:
    """Resume ``run_dir`` for ``frames`` frames past its last checkpoint, and check it gets there."""
    last = max(int(path.name.split("-")[1]) for path in (run_dir / "checkpoints").glob("checkpoint-*"))
    resumed = run_cli("deeprl.train", f"resume={run_dir}", f"total_frames={last + frames}")
    assert resumed.returncode == 0, resumed.stderr
    assert read_summary(run_dir)["frames"] == last + frames


# The files whose tests start Ray: ray.init joins a cluster another test left running on this machine,
# so under pytest-xdist they run one after another on one worker
RAY_FILES = {"test_ray.py", "test_sweeps.py"}
# The files whose module fixture costs more than spreading their tests would save: a pip install of the
# plugin example, RLHF's supervised run
SHARED_FIXTURE_FILES = {"test_plugins.py", "test_rlhf.py"}


def pytest_collection_modifyitems(config, items):
    """Under ``pytest -m slow --dist loadgroup`` (.ci/run's slow tier) the files that start Ray share one
    worker, and so does each file whose module fixture is worth building once; every other test goes to
    whichever worker is free, so that no long file holds one worker while the other idles."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        name = item.path.name
        if name in RAY_FILES or name in SHARED_FIXTURE_FILES:
            item.add_marker(pytest.mark.xdist_group("ray" if name in RAY_FILES else name))



def pytest_terminal_summary(terminalreporter, config):
    """With ``DEEPRL_SKIPPED_FOR_EXTRAS=<file>`` set, write there the node id of each test (or module) that
    skipped for want of an extra, one a line, for ``pytest @<file>`` to run once the extras are in: .ci/run
    runs the fast tier first with the test extra alone, as the README installs it, then what that skipped."""
    path = os.environ.get("DEEPRL_SKIPPED_FOR_EXTRAS")
    if not path or hasattr(config, "workerinput"):  # the controller writes it, not an xdist worker
        return
    skipped = [report.nodeid for report in terminalreporter.stats.get("skipped", [])
               if isinstance(report.longrepr, tuple) and "extra: pip install" in str(report.longrepr[2])]
    Path(path).write_text("".join(f"{nodeid}\n" for nodeid in dict.fromkeys(skipped)))
