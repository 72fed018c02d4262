"""A full disk stops the run with one line: the checkpoint that does not fit is checked before any
tensor is written (a memory-mapped write to a full filesystem is a SIGBUS), its staging directory
is removed, and the checkpoints before it stay intact and loadable."""

import subprocess
import sys

import pytest
from conftest import TINY, run_cli, tiny_with

import deeprl
from deeprl.run import checkpoints
from deeprl.run.checkpoints import NoSpace, verification_failure

pytestmark = pytest.mark.slow


@pytest.fixture
def small_filesystem(tmp_path):
    """A 3 MB tmpfs (root only; CI's containers run as root)."""
    mount_point = tmp_path / "fs"
    mount_point.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(mount_point)], capture_output=True)
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    yield mount_point
    subprocess.run(["umount", "-l", str(mount_point)], check=False)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="tmpfs is Linux's")
def test_a_full_disk_stops_with_one_line_and_keeps_the_checkpoints_before(small_filesystem):
    run_dir = small_filesystem / "run"
    # CartPole's replay buffer grows ~0.3 MB per 5,120 frames: the third checkpoint does not fit in 3 MB.
    proc = run_cli("deeprl.train", "algo=dqn", "total_frames=60000", "checkpoint.interval_frames=5000",
                   "progress=off", "eval.video=false", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 4, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"deeprl: error: checkpoint: no space left on {run_dir / 'checkpoints'} "
                                  "(a checkpoint needs about ")
    assert proc.stderr.rstrip().endswith(f"resume with: python -m deeprl.train resume={run_dir}")
    assert "no space left" in (run_dir / "train.log").read_text()  # the log keeps the line too
    checkpoints = sorted((run_dir / "checkpoints").iterdir())
    assert [c.name for c in checkpoints] == ["checkpoint-000000005120", "checkpoint-000000010240"]  # no staging left
    assert all(verification_failure(c) is None for c in checkpoints)
    evaluated = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert evaluated.returncode == 0, evaluated.stderr


def test_a_checkpoint_that_does_not_fit_raises_before_writing(tmp_path, monkeypatch):
    import shutil

    run_dir = tmp_path / "run"
    real = shutil.disk_usage
    # The first checkpoint (256 frames) fits, then the filesystem "fills": 10 kB free.
    saves = []

    def disk_usage(path):
        saves.append(path)
        usage = real(path)
        return usage._replace(free=usage.free if len(saves) == 1 else 10_000)

    monkeypatch.setattr(checkpoints.shutil, "disk_usage", disk_usage)
    with pytest.raises(NoSpace, match=r"no space left on .*checkpoints \(a checkpoint needs about 0\.\d MB, 0\.0 MB are free\)"):
        deeprl.learn("dqn", overrides=[*TINY, "logger=none", "eval.video=false"], run_dir=run_dir)
    assert [c.name for c in (run_dir / "checkpoints").iterdir()] == ["checkpoint-000000000256"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="tmpfs is Linux's")
def test_a_disk_another_program_fills_stops_the_run_in_one_line_with_its_checkpoints(small_filesystem):
    run_dir = small_filesystem / "run"
    # once the first checkpoint is written, the network fills the filesystem: TensorBoard's event writer is
    # the first to find it full (it wrote a 90-line traceback from its thread and the run exited 1)
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *tiny_with("total_frames=4096"), "eval.video=false",
                   "network._target_=nan_networks.FillsDiskAfter", f"+network.run_dir={run_dir}",
                   f"+network.path={small_filesystem / 'filler'}")
    assert proc.returncode == 4, proc.stderr
    assert proc.stderr == (f"deeprl: error: logger tensorboard: no space left on {run_dir}; the checkpoints before it "
                           f"are intact; free some space, then resume with: python -m deeprl.train resume={run_dir}\n")
    saved = sorted((run_dir / "checkpoints").glob("checkpoint-*"))
    assert saved and all(verification_failure(c) is None for c in saved)
    (small_filesystem / "filler").unlink()
    evaluated = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--trust-run-code")  # its test network
    assert evaluated.returncode == 0, evaluated.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="tmpfs is Linux's")
def test_a_disk_full_before_the_run_starts_is_one_line_and_leaves_nothing(small_filesystem):
    from nan_networks import fill

    fill(small_filesystem / "filler")
    run_dir = small_filesystem / "runs" / "run"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY)
    assert proc.returncode == 4
    assert proc.stderr == (f"deeprl: error: run directory: no space left on {run_dir}; nothing was kept; free some "
                           "space, then run again\n")
    assert [p.name for p in small_filesystem.iterdir()] == ["filler"]  # no run.lock, no empty directories
