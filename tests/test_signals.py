"""SIGTERM (what a scheduler sends before it kills) and SIGINT (Ctrl-C) finish the current batch,
write a checkpoint, say how to resume in one line and exit with the shell's status (143, 130); the
resumed run continues the curve."""

import os
import re
import signal
import subprocess
import sys
import time

import pytest
from conftest import REPO, read_summary, run_cli, scalars, tiny_with


@pytest.mark.parametrize("sig, status", [(signal.SIGTERM, 143), (signal.SIGINT, 130)], ids=["SIGTERM", "SIGINT"])
def test_a_signal_saves_a_checkpoint_and_exits_with_its_status(tmp_path, sig, status):
    run_dir = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}", *tiny_with("total_frames=1000000")],
        cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    deadline = time.monotonic() + 120
    while not list((run_dir / "checkpoints").glob("checkpoint-*")) and time.monotonic() < deadline:
        time.sleep(0.2)  # training is under way once the first checkpoint is written
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    match = re.fullmatch(rf"deeprl: interrupted at (\d+) frames; resume with: python -m deeprl.train resume={run_dir}\n", err)
    assert match, err
    frames = int(match.group(1))
    assert (run_dir / "checkpoints" / f"checkpoint-{frames:012d}").is_dir()  # saved at the frame it stopped

    resumed = run_cli("deeprl.train", f"resume={run_dir}", f"total_frames={frames + 256}")
    assert resumed.returncode == 0, resumed.stderr
    assert f"resumed {run_dir} at {frames} frames" in resumed.stdout
    assert read_summary(run_dir)["frames"] == frames + 256
    steps = [s for s, _ in scalars(run_dir)["loss/td"]]
    assert steps == sorted(set(steps)) and steps[-1] == frames + 256
