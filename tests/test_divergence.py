"""NaN and infinities stop a run: one line naming the quantity and the frame, exit status 3,
``summary.json`` saying so, the checkpoints from before it kept, and the value reported in
TensorBoard rather than dropped."""

import math

import pytest
from conftest import TINY, read_summary, run_cli, scalars, tiny_with

pytestmark = pytest.mark.slow


def _checkpoint_frames(run_dir):
    return sorted(int(p.name.split("-")[-1]) for p in (run_dir / "checkpoints").glob("checkpoint-*"))


@pytest.mark.parametrize("algo, calls, quantity", [
    ("dqn", 40, "loss/td"),
    ("ppo", 40, "actor logits (in the loss)"),
    ("ppo", 0, "actor logits (while collecting)"),
])
def test_a_non_finite_loss_or_policy_stops_the_run(tmp_path, algo, calls, quantity):
    run_dir = tmp_path / "run"
    extra = TINY if algo == "dqn" else ["total_frames=4096", "algo.frames_per_batch=256", "algo.minibatch_size=64",
                                        "eval.episodes=2", "progress=off"]
    proc = run_cli("deeprl.train", f"algo={algo}", f"hydra.run.dir={run_dir}",
                   *tiny_with("total_frames=4096", "checkpoint.interval_frames=256", base=extra),
                   "network._target_=nan_networks.NaNAfter", f"+network.calls={calls}")
    assert proc.returncode == 3, proc.stderr
    summary = read_summary(run_dir)
    frames = summary["diverged_at_frames"]
    assert proc.stderr.strip() == (f"deeprl: error: diverged: {quantity} is nan at {frames} frames; training stopped "
                                   "before this batch's checkpoint (summary.json: \"diverged\": true)")
    assert "Traceback" not in proc.stderr
    assert summary["diverged"] is True and summary["diverged_quantity"] == quantity and summary["frames"] == frames
    assert frames < 4096 and all(f < frames for f in _checkpoint_frames(run_dir))  # none from the bad batch
    if calls:
        assert _checkpoint_frames(run_dir)  # the finite ones before it stay
    if quantity == "loss/td":  # reported, not dropped
        assert math.isnan(scalars(run_dir)["loss/td"][-1][1])


def test_a_finite_run_says_it_did_not_diverge(tmp_path):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *TINY, "logger=none")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(tmp_path / "run")["diverged"] is False
