"""One run per directory: a second run on a directory in use refuses in one line naming the other
process; once that process is gone (even by SIGKILL) its successor takes the directory over."""

import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import REPO, TINY, read_summary, run_cli, tiny_with

pytestmark = pytest.mark.slow


def test_a_second_run_on_a_busy_directory_refuses_and_a_killed_runs_successor_takes_over(tmp_path):
    run_dir = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    first = subprocess.Popen([sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}",
                              *tiny_with("total_frames=1000000")], cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list((run_dir / "checkpoints").glob("checkpoint-*")) and time.monotonic() < deadline:
            time.sleep(0.2)
        config = (run_dir / "config.yaml").read_text()
        second = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "seed=7")
        assert second.returncode == 2
        # nothing of the refused run in the directory: the first run's config.yaml intact, no .hydra/
        assert (run_dir / "config.yaml").read_text() == config and not (run_dir / ".hydra").exists()
        assert second.stderr.strip().startswith(f"deeprl: error: run directory: {run_dir} is in use by process {first.pid};")
        assert first.poll() is None  # the first run was left alone
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    saved = max(int(p.name.split("-")[-1]) for p in (run_dir / "checkpoints").glob("checkpoint-*"))
    resumed = run_cli("deeprl.train", f"resume={run_dir}", f"total_frames={saved + 256}")
    assert resumed.returncode == 0, resumed.stderr
    assert read_summary(run_dir)["frames"] == saved + 256
