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


@pytest.fixture
def tiny():
    return list(TINY)
