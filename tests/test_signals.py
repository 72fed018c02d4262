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

pytestmark = pytest.mark.slow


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


SIGNALS = [(signal.SIGTERM, 143), (signal.SIGINT, 130)]


def _signalled_run(run_dir, *network: str) -> subprocess.CompletedProcess:
    return run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *tiny_with("total_frames=2048"),
                   "network._target_=nan_networks.SignalsAfter", *network)


@pytest.mark.parametrize("sig, status", SIGNALS, ids=["SIGTERM", "SIGINT"])
def test_a_signal_before_the_run_takes_its_directory_is_one_line_and_leaves_nothing(tmp_path, sig, status):
    run_dir = tmp_path / "runs" / "run"
    proc = _signalled_run(run_dir, "+network.calls=-1", f"+network.signal={sig.name}")  # while the networks are built
    assert proc.returncode == status
    assert proc.stderr == f"deeprl: interrupted ({sig.name}) before the run began; nothing was written\n"
    assert not (tmp_path / "runs").exists()  # Hydra made both; both are gone


def test_a_second_signal_before_the_first_checkpoint_is_one_line_and_the_same_command_starts_over(tmp_path):
    run_dir = tmp_path / "run"
    proc = _signalled_run(run_dir, "+network.calls=0", "+network.times=2")  # the first update: no checkpoint yet
    assert proc.returncode == 143
    assert proc.stderr == (f"deeprl: interrupted (SIGTERM twice) before the run's first checkpoint: nothing to resume; "
                           f"the same command starts it over in {run_dir}\n")
    assert (run_dir / "train.log").read_text().endswith("deeprl: interrupted (SIGTERM twice) at once\n")
    logged = scalars(run_dir)
    stopped_at = max(s for points in logged.values() for s, _ in points)  # the warm-up batches' episodes

    again = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *tiny_with("total_frames=512"))
    assert again.returncode == 0, again.stderr
    assert again.stdout.splitlines()[0] == (f"deeprl: note: {run_dir} held a run that stopped before its first "
                                            "checkpoint; removed its config.yaml, tb, train.log and started over")
    assert len(list((run_dir / "tb").glob("events.out.tfevents.*"))) == 1  # the stopped run's events are gone
    steps = [s for s, _ in scalars(run_dir)["train/episode_return"]]
    assert steps == sorted(set(steps)) and steps[0] <= stopped_at  # one curve, from the start
    assert read_summary(run_dir)["frames"] == 512


def test_a_second_signal_after_a_checkpoint_is_one_line_and_the_run_resumes(tmp_path):
    run_dir = tmp_path / "run"
    proc = _signalled_run(run_dir, f"+network.run_dir={run_dir}", "+network.times=2", "+network.signal=SIGINT")
    assert proc.returncode == 130
    assert proc.stderr == (f"deeprl: interrupted (SIGINT twice) before this batch's checkpoint; resume from its last "
                           f"checkpoint with: python -m deeprl.train resume={run_dir}\n")
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768", "--trust-run-code")  # its test network
    assert resumed.returncode == 0, resumed.stderr
    assert f"resumed {run_dir} at 256 frames" in resumed.stdout


# SAC on a Pendulum whose episodes last 10^8 steps: an evaluation that would run for hours (a young
# Atari agent's plays each game to ALE's 27,000-step limit, many minutes)
ENDLESS_EVALUATION = ["algo=sac", "env=pendulum", "env.max_episode_steps=100000000", "eval.video=false",
                      *tiny_with("total_frames=1000000", "checkpoint.interval_frames=128", "eval.interval_frames=256",
                                 base=[o for o in tiny_with() if not o.startswith("algo.eps_anneal")])]


@pytest.mark.parametrize("when, overrides, frames", [
    ("during training", [], 256),  # the evaluation at 256 frames, after the checkpoint at 128
    ("in the final evaluation", ["total_frames=256", "eval.interval_frames=1024"], 256),
])
def test_a_signal_stops_an_evaluation_at_its_next_step(tmp_path, when, overrides, frames):
    """One SIGTERM stops an evaluation that would run for hours at its next step: the batch's checkpoint
    (or the final one) is there, exit 143 and the resume line, well within a scheduler's SIGKILL."""
    run_dir = tmp_path / "run"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    proc = subprocess.Popen([sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}",
                             *tiny_with(*overrides, base=ENDLESS_EVALUATION)],
                            cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        first = run_dir / "checkpoints" / f"checkpoint-{frames if overrides else 128:012d}"
        while not first.is_dir() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert first.is_dir(), "no checkpoint within 120 s"
        time.sleep(3)  # the batches to 256 frames take a fraction of that: the evaluation is stepping
        assert proc.poll() is None
        sent = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 143, (when, err)
    assert time.monotonic() - sent < 30, when  # Slurm's default KillWait
    assert err == f"deeprl: interrupted at {frames} frames; resume with: python -m deeprl.train resume={run_dir}\n", (when, err)
    assert (run_dir / "checkpoints" / f"checkpoint-{frames:012d}").is_dir()
    assert not (run_dir / "summary.json").exists()
    assert "eval/episode_return" not in scalars(run_dir)  # the stopped evaluation logged nothing


@pytest.mark.parametrize("sig, status", SIGNALS, ids=["SIGTERM", "SIGINT"])
def test_a_signal_in_the_first_instants_of_a_command_is_one_line_and_its_status(tmp_path, sig, status):
    """From the package's import on (before the command's own handlers, while torch and Hydra import),
    a signal is one line; tried at delays across the first seconds (torch's and TorchRL's imports: a
    signal in the middle of a module's body waits for its end)."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": f"{REPO}:{REPO / 'tests'}"}
    for delay in (0.15, 0.25, 0.4, 0.6, 0.8, 0.9, 1.0, 1.2, 1.5):
        run_dir = tmp_path / f"run-{delay}"
        proc = subprocess.Popen([sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}"], cwd=tmp_path,
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == status, (delay, err)
        at_batch_end = re.fullmatch(rf"deeprl: interrupted at (\d+) frames; resume with: python -m deeprl\.train "
                                    rf"resume={re.escape(str(run_dir))}\n", err)
        if at_batch_end:  # it waited for imports that ran on into the loop, which stopped at its batch's end
            assert (run_dir / "checkpoints" / f"checkpoint-{int(at_batch_end[1]):012d}").is_dir(), (delay, err)
            continue
        later = (f"deeprl: interrupted ({sig.name}) before the run's first checkpoint: nothing to resume; "
                 f"the same command starts it over in {run_dir}\n")
        assert err in (f"deeprl: interrupted ({sig.name}) while starting; nothing was written\n",
                       f"deeprl: interrupted ({sig.name}) before the run began; nothing was written\n", later), (delay, err)
        assert run_dir.exists() == (err == later), (delay, err)
