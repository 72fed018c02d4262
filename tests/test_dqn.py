"""DQN: the TD target's handling of termination vs truncation, seeded determinism, resume."""

import os
import signal
import subprocess
import sys
import time

import pytest
import torch
from conftest import REPO, TINY, scalars
from tensordict import TensorDict
from torch import nn

import deeprl
from deeprl.algos.dqn import DQN, make_n_step
from deeprl.envs import make_env
from deeprl.train import resolve_config


def _first_two_features() -> nn.Module:
    """Q(s) = (s[0], s[1]): a network whose Q-values we can read off the observation."""
    net = nn.Linear(4, 2, bias=False)
    with torch.no_grad():
        net.weight.copy_(torch.tensor([[1.0, 0, 0, 0], [0, 1.0, 0, 0]]))
    return net


@pytest.mark.parametrize("double_dqn", [False, True])
def test_td_target_bootstraps_through_truncation_not_termination(double_dqn):
    gamma, reward, next_q = 0.9, 1.0, torch.tensor([3.0, 5.0])
    cfg = resolve_config(["algo.loss=l2", f"algo.gamma={gamma}", f"algo.double_dqn={str(double_dqn).lower()}"])
    env = make_env("cartpole")
    agent = DQN(cfg, env, network=_first_two_features())

    def loss_for(terminated: bool, truncated: bool) -> float:
        flag = lambda v: torch.tensor([[v]])  # noqa: E731
        td = TensorDict(
            {
                "observation": torch.zeros(1, 4),  # Q(s, .) = 0, so the loss is target**2
                "action": torch.tensor([[1, 0]]),
                "next": {
                    "observation": torch.cat([next_q, torch.zeros(2)]).unsqueeze(0),
                    "reward": torch.tensor([[reward]]),
                    "terminated": flag(terminated),
                    "truncated": flag(truncated),
                    "done": flag(terminated or truncated),
                },
            },
            batch_size=[1],
        )
        return agent.losses(td).total.item()

    assert loss_for(terminated=True, truncated=False) == pytest.approx(reward**2)
    bootstrapped = reward + gamma * next_q.max().item()
    assert loss_for(terminated=False, truncated=True) == pytest.approx(bootstrapped**2)
    assert loss_for(terminated=False, truncated=False) == pytest.approx(bootstrapped**2)


def _trajectory(first: int, steps: int, terminal_at: set[int]) -> TensorDict:
    """One env copy's [1, steps] batch: observation (t, 0, 0, 0) at step t, reward 1, episodes
    terminating where t is in ``terminal_at``."""
    t = torch.arange(first, first + steps, dtype=torch.float32)
    term = torch.tensor([int(i) in terminal_at for i in t]).view(1, steps, 1)
    obs = lambda v: torch.stack([v, 0 * v, 0 * v, 0 * v], -1).unsqueeze(0)  # noqa: E731
    return TensorDict(
        {
            "observation": obs(t),
            "action": torch.tensor([[1, 0]]).expand(1, steps, 2),
            "next": {"observation": obs(t + 1), "reward": torch.ones(1, steps, 1), "done": term,
                     "terminated": term.clone(), "truncated": torch.zeros_like(term)},
        },
        batch_size=[1, steps],
    )


def test_n_step_targets_sum_rewards_and_stop_bootstrapping_at_termination():
    gamma = 0.5
    cfg = resolve_config(["algo.loss=l2", f"algo.gamma={gamma}", "algo.n_steps=3", "algo.double_dqn=false"])
    n_step = make_n_step(cfg.algo)
    # Two batches of one copy; the episode terminates on step 4 (its "next" is terminal).
    first = n_step.inv(_trajectory(0, 4, {4}))
    second = n_step.inv(_trajectory(4, 4, {4}))
    windows = torch.cat([first, second], 1)[0]  # steps 0..4: the last 3 wait for the next batch
    assert windows["observation"][:, 0].tolist() == [0, 1, 2, 3, 4]
    assert windows["next", "observation"][:, 0].tolist() == [3, 4, 5, 5, 5]  # windows stop at the end
    assert windows["next", "reward"].squeeze(-1).tolist() == pytest.approx([1.75, 1.75, 1.75, 1.5, 1.0])
    assert windows["next", "terminated"].squeeze(-1).tolist() == [False, False, True, True, True]

    # Through DQN's loss, Q(s) = (s[0], s[1]): target = n-step reward + gamma^k max Q(s_t+k), unless terminated.
    env = make_env("cartpole")
    agent = DQN(cfg, env, network=_first_two_features())
    step0 = windows[:1].clone()
    step0["observation"] = torch.zeros(1, 4)  # Q(s, .) = 0: the loss is target**2
    assert agent.losses(step0).total.item() == pytest.approx((1.75 + gamma**3 * 3) ** 2)
    step2 = windows[2:3].clone()
    step2["observation"] = torch.zeros(1, 4)
    assert agent.losses(step2).total.item() == pytest.approx(1.75**2)  # ends in a termination
    assert make_n_step(resolve_config([]).algo) is None


def test_n_step_dqn_trains_through_the_cli(tmp_path):
    summary = _learn(tmp_path, "nstep", "algo.n_steps=3")
    assert summary["frames"] == 512 and summary["updates"] > 0


def _learn(tmp_path, name, *overrides):
    return deeprl.learn("dqn", overrides=[*TINY, "progress=off", *overrides], run_dir=tmp_path / name)


@pytest.mark.slow
def test_same_seed_gives_identical_losses_and_returns(tmp_path):
    a, b, c = (_learn(tmp_path, n, f"seed={s}") for n, s in (("a", 3), ("b", 3), ("c", 4)))
    sa, sb, sc = (scalars(tmp_path / n) for n in "abc")
    for tag in ("loss/td", "train/episode_return", "train/q_mean", "eval/episode_return"):
        assert sa[tag] == sb[tag], tag
    assert a["eval_returns"] == b["eval_returns"]
    assert sa["loss/td"] != sc["loss/td"]  # and the seed matters


def test_resume_continues_frames_and_curve(tmp_path):
    first = _learn(tmp_path, "run")
    assert first["frames"] == 512
    eps_before = scalars(tmp_path / "run")["train/epsilon"][-1][1]
    resumed = deeprl.learn(
        "dqn", overrides=[*TINY, "progress=off", f"resume={tmp_path / 'run'}", "total_frames=1024"]
    )
    assert resumed["frames"] == 1024 and resumed["run_dir"] == str(tmp_path / "run")
    curve = scalars(tmp_path / "run")
    steps = [s for s, _ in curve["loss/td"]]
    assert steps == sorted(set(steps)), "the resumed curve must continue, not restart at 0"
    assert steps[0] <= 512 < steps[-1] == 1024
    after = [v for s, v in curve["train/epsilon"] if s > 512]
    assert after[0] <= eps_before  # exploration restored, not reset to eps_start
    assert resumed["wall_seconds"] > first["wall_seconds"]  # wall-clock accumulates over sessions


def test_resume_refuses_a_missing_run_directory(tmp_path):
    with pytest.raises(deeprl.ConfigError, match="resume: expected a run directory holding config.yaml"):
        resolve_config([f"resume={tmp_path / 'nowhere'}"])


def test_stop_on_solve_ends_training_at_the_first_solving_evaluation(tmp_path):
    summary = _learn(tmp_path, "run", "eval.stop_on_solve=true", "env.solved_return=0")
    assert summary["stopped_on_solve"] and summary["frames"] == 256  # the first evaluation
    assert summary["solved"]
    assert not _learn(tmp_path, "full")["stopped_on_solve"]


def test_hard_target_update_and_plain_dqn_run(tmp_path):
    summary = _learn(tmp_path, "hard", "algo.target_update=hard", "algo.target_update_interval=4", "algo.double_dqn=false")
    assert summary["frames"] == 512 and summary["updates"] > 0


@pytest.mark.slow
def test_killed_run_leaves_a_loadable_checkpoint(tmp_path):
    """SIGKILL in the middle of training: the latest checkpoint still loads and resumes."""
    run_dir = tmp_path / "run"
    args = [a for a in TINY if not a.startswith(("total_frames", "checkpoint.interval"))]
    proc = subprocess.Popen(
        [sys.executable, "-m", "deeprl.train", f"hydra.run.dir={run_dir}", "total_frames=200000",
         "checkpoint.interval_frames=64", "logger=none", *args],
        cwd=REPO, env={**os.environ, "OMP_NUM_THREADS": "1"}, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    ckpts = run_dir / "checkpoints"
    while time.monotonic() < deadline and len(list(ckpts.glob("checkpoint*"))) < 2:
        time.sleep(0.05)
    time.sleep(0.3)  # somewhere inside the next save or update
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    returns = deeprl.evaluate_run(run_dir, episodes=2)
    assert returns.shape == (2,)
    resumed = deeprl.learn("dqn", overrides=[f"resume={run_dir}", "total_frames=1024", "progress=off"])
    assert resumed["frames"] >= 1024


@pytest.mark.parametrize("transitions", [300, 1500], ids=["partly-filled", "wrapped-around"])
def test_a_checkpointed_replay_buffer_holds_its_transitions_not_its_capacity(tmp_path, transitions):
    from tensordict import TensorDict
    from torchrl.checkpoint import Checkpoint
    from torchrl.data import LazyTensorStorage, ReplayBuffer

    from deeprl.run.replay_storage import save_filled_part_only

    def buffer():
        rb = ReplayBuffer(storage=LazyTensorStorage(1000), batch_size=8)
        save_filled_part_only(rb.storage)
        return rb

    data = TensorDict({"observation": torch.rand(transitions, 2, 10, 10) > 0.5,
                       "action": torch.arange(transitions)}, batch_size=[transitions])
    saved = buffer()
    saved.extend(data)
    Checkpoint(replay_buffer=saved).save(tmp_path / "ckpt")
    (obs_file,) = (tmp_path / "ckpt").rglob("observation.memmap")
    assert obs_file.stat().st_size == min(transitions, 1000) * 2 * 10 * 10  # bools, only what is held

    restored = buffer()
    Checkpoint(replay_buffer=restored).load(tmp_path / "ckpt")
    assert len(restored) == len(saved) == min(transitions, 1000)
    assert (restored.storage[:] == saved.storage[:]).all()
    more = TensorDict({"observation": torch.ones(5, 2, 10, 10, dtype=torch.bool),
                       "action": torch.full((5,), -1)}, batch_size=[5])
    saved.extend(more)
    restored.extend(more)  # the writer's cursor came back too: the next writes land in the same slots
    assert (restored.storage[:] == saved.storage[:]).all()


@pytest.mark.slow
@pytest.mark.parametrize("change, message", [
    ("network.hidden_sizes=[64]",
     "network.hidden_sizes: a resumed run keeps its network (network.hidden_sizes=[128, 128]), got [64]"),
    ("network=minatar_cnn", "network: a resumed run keeps its network (deeprl.nets.MLP), got network=minatar_cnn"),
    ("algo=ppo", "algo: a resumed run keeps its algo (dqn), got 'ppo'"),
])
def test_a_resume_that_cannot_apply_is_refused_and_changes_nothing(tmp_path, change, message):
    from conftest import run_cli

    run_dir = tmp_path / "run"
    assert run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "logger=none").returncode == 0
    before = {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    proc = run_cli("deeprl.train", f"resume={run_dir}", change, "total_frames=1024")
    assert proc.returncode == 2 and proc.stderr.strip() == f"deeprl: error: {message}", proc.stderr
    assert {p: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == before  # not one byte changed
