"""RLHF (*Module 4*, "RLHF"): the simulated labeller, the segments it compares, the Bradley-Terry
reward model, PPO's reward against it with the KL penalty, and the three steps from the CLI."""

import math
import re
import shutil

import pytest
import torch
from conftest import read_summary, run_cli, scalars
from omegaconf import OmegaConf
from payloads import redirect
from tensordict import TensorDict

from deeprl.algos.rlhf import RewardModel, bradley_terry_loss, correlation, fit_reward_model, preferences, segments

SMALL_NET = ["network.hidden_sizes=[16]"]


def test_the_bradley_terry_loss_is_the_cross_entropy_of_the_labels():
    """By hand: S_A - S_B = 2 and y = 1 cost -log sigmoid(2); y = 1/2 costs the mean of both sides.
    Torch's binary cross-entropy on the logit S_A - S_B is the oracle."""
    a, b = torch.tensor([2.0, 0.5, -1.0]), torch.tensor([0.0, 1.5, -1.0])
    y = torch.tensor([1.0, 0.0, 0.5])
    hand = -(math.log(torch.sigmoid(torch.tensor(2.0))) + math.log(torch.sigmoid(torch.tensor(1.0))) + math.log(0.5)) / 3
    assert bradley_terry_loss(a, b, y).item() == pytest.approx(hand, rel=1e-6)
    oracle = torch.nn.functional.binary_cross_entropy_with_logits(a - b, y)
    assert bradley_terry_loss(a, b, y).item() == pytest.approx(oracle.item(), rel=1e-6)


def test_the_labeller_is_boltzmann_rational_in_the_true_return():
    ra, rb = torch.tensor([3.0, 1.0, 2.0]), torch.tensor([1.0, 3.0, 2.0])
    assert preferences(ra, rb, 0.0, torch.Generator()).tolist() == [1.0, 0.0, 0.5]  # T = 0: the higher, ties halved
    n = 20000
    for diff, temperature in ((1.0, 1.0), (1.0, 4.0), (-2.0, 1.0)):
        y = preferences(torch.full((n,), diff), torch.zeros(n), temperature, torch.Generator().manual_seed(0))
        p = 1 / (1 + math.exp(-diff / temperature))
        assert set(y.unique().tolist()) <= {0.0, 1.0}
        assert y.mean().item() == pytest.approx(p, abs=4 * math.sqrt(p * (1 - p) / n))  # 4 standard errors


def _rollout():
    """Copy 0 terminates at its 5th step; copy 1 is truncated at its 10th; reward 1 a step (CartPole's)."""
    copies, horizon = 2, 12
    t = torch.arange(horizon)
    steps = torch.stack([t < 5, t < 10])
    terminated = torch.stack([t == 4, torch.zeros(horizon, dtype=torch.bool)])
    truncated = torch.stack([torch.zeros(horizon, dtype=torch.bool), t == 9])
    observation = (10 * torch.arange(copies)[:, None] + t).float()[..., None]  # 10 c + t: which step it is
    return TensorDict({"observation": observation, "action": torch.zeros(copies, horizon, dtype=torch.long),
                       "next": {"reward": torch.ones(copies, horizon, 1), "terminated": terminated[..., None],
                                "truncated": truncated[..., None]}}, batch_size=[copies, horizon]), steps


def test_segments_end_early_only_where_their_episode_terminates():
    rollout, steps = _rollout()
    seg = segments(rollout, steps, 4000, 4, torch.Generator().manual_seed(0))
    copy = (seg["observation"][:, 0, 0] // 10).long()
    start = seg["observation"][:, 0, 0] % 10
    truncated = copy == 1
    assert truncated.any() and (~truncated).any()
    # the truncated episode: every segment whole, inside its 10 steps, all starts 0..6 drawn
    assert seg["valid"][truncated].all() and set(start[truncated].long().tolist()) == set(range(7))
    # the terminated one: starts 0..4; a segment is cut where the episode ends, its return the steps left
    assert set(start[~truncated].long().tolist()) == set(range(5))
    assert torch.equal(seg["returns"][~truncated], (5 - start[~truncated]).clamp(max=4))
    assert torch.equal(seg["returns"], seg["valid"].sum(-1).float())
    # a valid step is the step it says it is: consecutive from the start
    t = seg["observation"][..., 0] % 10
    assert torch.equal(t[seg["valid"]], (start[:, None] + torch.arange(4))[seg["valid"]])


def test_the_reward_model_learns_the_reward_the_labeller_ranks_by():
    """A linear true reward r(s) = s1 - 2 s2 over random segments: after the fit, r_hat ranks held-out
    pairs as the true returns do, and its segment sums correlate with them."""
    g = torch.Generator().manual_seed(0)

    def pairs(n):
        obs = torch.randn(2 * n, 5, 3, generator=g)
        seg = {"observation": obs, "action": torch.zeros(2 * n, 5, dtype=torch.long),
               "valid": torch.ones(2 * n, 5, dtype=torch.bool), "returns": (obs[..., 0] - 2 * obs[..., 1]).sum(-1)}
        a, b = ({k: v[i] for k, v in seg.items()} for i in (slice(0, n), slice(n, None)))
        return a, b, preferences(a["returns"], b["returns"], 1.0, g)

    model = RewardModel(torch.nn.Linear(3, 2))
    train, (test_a, test_b, _) = pairs(500), pairs(500)
    fit_reward_model(model, torch.optim.Adam(model.net.parameters(), lr=0.01), train, 1000, g)
    with torch.no_grad():
        said = model.segment_returns(test_a) > model.segment_returns(test_b)
        scores = torch.cat([model.segment_returns(test_a), model.segment_returns(test_b)])
    assert (said == (test_a["returns"] > test_b["returns"])).double().mean() > 0.9
    assert correlation(scores, torch.cat([test_a["returns"], test_b["returns"]])) > 0.95


def _agent(tmp_path, *overrides):
    """An RLHF agent on the torch CartPole (its supervised policy not loaded), as the CLI composes it."""
    from deeprl.algos import catalogue
    from deeprl.algos.rlhf import RLHF
    from deeprl.config.composition import compose

    cfg = compose(["algo=rlhf", "env=cartpole", "env.num_envs=2", f"algo.sft={tmp_path}", *SMALL_NET, *overrides], catalogue())
    env, _ = RLHF.make_envs(cfg)
    return RLHF(cfg, env), env


def test_ppo_is_trained_on_the_reward_model_less_the_kl_to_the_supervised_policy(tmp_path):
    """r_t = r_hat(s, a) - beta (log pi_old(a|s) - log pi_sft(a|s)), by hand on a rollout; the env's
    reward is not read."""
    agent, env = _agent(tmp_path, "algo.kl_coef=0.5")
    with torch.no_grad():
        for p in agent.sft.parameters():
            p.add_(0.3)  # pi_sft no longer pi
    data = env.rollout(6, agent.actor, break_when_any_done=False)
    data["next", "reward"] = torch.full_like(data["next", "reward"], 1e6)
    reward = agent.training_reward(data)
    obs, action = data["observation"], data["action"].argmax(-1)
    r_hat = agent.reward_net(obs).gather(-1, action[..., None]).squeeze(-1)
    log_sft = torch.log_softmax(agent.sft.module(obs), -1).gather(-1, action[..., None]).squeeze(-1)
    hand = r_hat - 0.5 * (data["action_log_prob"] - log_sft)
    assert reward.shape == data["next", "reward"].shape
    assert torch.allclose(reward.squeeze(-1), hand.detach(), atol=1e-6)
    assert (data["kl_to_sft"] != 0).any()


def test_the_model_return_sums_r_hat_over_episodes_that_cross_batches(tmp_path):
    agent, _ = _agent(tmp_path)
    done = torch.zeros(2, 3, dtype=torch.bool)
    done[0, 1] = True  # copy 0 ends at its 2nd step; copy 1 runs on into the next batch
    first = TensorDict({"model_reward": torch.tensor([[1.0, 2.0, 4.0], [1.0, 1.0, 1.0]]),
                        "next": {"done": done[..., None]}}, batch_size=[2, 3])
    assert agent.model_return(first).item() == 3.0
    done = torch.zeros(2, 3, dtype=torch.bool)
    done[:, 0] = True
    second = TensorDict({"model_reward": torch.tensor([[8.0, 0.0, 0.0], [5.0, 0.0, 0.0]]),
                         "next": {"done": done[..., None]}}, batch_size=[2, 3])
    assert agent.model_return(second).item() == pytest.approx(((4 + 8) + (3 + 5)) / 2)
    empty = TensorDict({"model_reward": torch.zeros(2, 3), "next": {"done": torch.zeros(2, 3, 1, dtype=torch.bool)}},
                       batch_size=[2, 3])
    assert agent.model_return(empty) is None


PPO_TINY = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.minibatch_size=32", "algo.epochs=1",
            "eval.episodes=2", "eval.interval_frames=128", "checkpoint.interval_frames=128", "eval.video=false",
            "progress=lines"]
RLHF_TINY = ["algo.comparisons=20", "algo.test_comparisons=20", "algo.segment_episodes=4", "algo.reward_updates=20",
             "algo.segment_epsilon=0.5", *PPO_TINY]


@pytest.fixture(scope="module")
def sft(tmp_path_factory):
    """Step 1: a behaviour-cloning run on CartPole from a tiny PPO run's policy."""
    tmp_path = tmp_path_factory.mktemp("step1")
    expert, sft = tmp_path / "expert", tmp_path / "sft"
    proc = run_cli("deeprl.train", "algo=ppo", "env=cartpole", *PPO_TINY, *SMALL_NET, f"hydra.run.dir={expert}")
    assert proc.returncode == 0, proc.stderr
    proc = run_cli("deeprl.train", "algo=behaviour_cloning", "env=cartpole", f"algo.expert={expert}", "algo.expert_episodes=2",
                   "algo.updates=20", "eval.episodes=2", "eval.video=false", *SMALL_NET, f"hydra.run.dir={sft}")
    assert proc.returncode == 0, proc.stderr
    return sft




def test_rlhf_starts_from_the_supervised_policy_and_logs_the_true_return_beside_the_models(tmp_path, sft):
    from deeprl.algos.experts import run_policy
    from deeprl.envs import make_env

    run = tmp_path / "rlhf"
    proc = run_cli("deeprl.train", "algo=rlhf", "env=cartpole", f"algo.sft={sft}", *RLHF_TINY, *SMALL_NET,
                   f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert "reward model: loss" in proc.stdout
    summary = read_summary(run)
    assert summary["reward_model_comparisons"] == 20 and summary["reward_model_segment_frames"] > 0
    assert 0.0 <= summary["reward_model_test_accuracy"] <= 1.0
    logged = scalars(run)
    for tag in ("train/episode_return", "train/model_reward", "train/kl_to_sft", "reward_model/test_accuracy",
                "eval/episode_return"):
        assert tag in logged, tag
    # the first batch was collected by pi_sft itself: its KL to pi_sft is 0
    assert logged["train/kl_to_sft"][0][1] == pytest.approx(0.0, abs=1e-6)
    # and the supervised policy is in the run's checkpoint, the same weights as the clone's
    env = make_env("cartpole", num_envs=1, seed=0)
    clone, _ = run_policy(sft, env)
    agent_cfg = OmegaConf.load(run / "config.yaml")
    assert agent_cfg.algo.name == "rlhf"
    from torchrl.checkpoint import Checkpoint

    from deeprl.algos.rlhf import RLHF, network_of
    from deeprl.run.checkpoints import newest_verified

    agent = RLHF(agent_cfg, env)
    Checkpoint(sft_policy=agent.sft).load(newest_verified(run / "checkpoints", "run"), components={"sft_policy"})
    for mine, theirs in zip(network_of(agent.sft).parameters(), network_of(clone[0]).parameters()):
        assert torch.equal(mine, theirs)
    # a resumed run needs neither the supervised run nor a new fit: its checkpoint has both models
    shutil.move(sft, sft.parent / "moved")
    try:
        proc = run_cli("deeprl.train", f"resume={run}", "total_frames=384")
    finally:
        shutil.move(sft.parent / "moved", sft)
    assert proc.returncode == 0, proc.stderr
    assert "reward model: loss" not in proc.stdout
    resumed = read_summary(run)
    assert resumed["frames"] == 384
    assert {k: v for k, v in resumed.items() if k.startswith("reward_model")} == {
        k: v for k, v in summary.items() if k.startswith("reward_model")}


def test_a_supervised_run_that_does_not_fit_is_one_line_and_nothing_is_written(tmp_path, sft):
    cases = [
        (["env=cartpole", *SMALL_NET], r"algo.sft: expected a finished run's directory .*got null"),
        (["env=cartpole", f"algo.sft={sft}", "network.hidden_sizes=[8]"], r"network: expected the supervised run's network"),
        (["env=cartpole", f"algo.sft={tmp_path / 'nothing'}", *SMALL_NET], r"algo.sft: "),
        (["env=cartpole_gym", f"algo.sft={sft}", *SMALL_NET],
         r"algo.sft: expected a run on env=cartpole_gym, got a run on env=cartpole"),
    ]
    for i, (args, line) in enumerate(cases):
        run = tmp_path / f"refused{i}"
        proc = run_cli("deeprl.train", "algo=rlhf", *RLHF_TINY, *args, f"hydra.run.dir={run}")
        assert proc.returncode == 2, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
        assert re.match("deeprl: error: " + line, proc.stderr.strip()), proc.stderr
        assert not run.exists()


@pytest.mark.slow
def test_rlhf_lifts_a_weak_clone_to_solve_cartpole_on_the_true_reward(tmp_path):
    """The decks' three steps on CartPole: PPO stopped early (a weak expert), its clone, then RLHF
    without the KL penalty, from 500 comparisons. The true return the clone reaches is far from 500;
    RLHF's final evaluation solves the task by the true reward."""
    expert, sft, run = tmp_path / "expert", tmp_path / "sft", tmp_path / "rlhf"
    for args in (["algo=ppo", "total_frames=6144", "eval.stop_on_solve=false", f"hydra.run.dir={expert}"],
                 ["algo=behaviour_cloning", f"algo.expert={expert}", f"hydra.run.dir={sft}"],
                 ["algo=rlhf", f"algo.sft={sft}", "algo.kl_coef=0", f"hydra.run.dir={run}"]):
        proc = run_cli("deeprl.train", "env=cartpole", "eval.video=false", "seed=1", *args)
        assert proc.returncode == 0, proc.stderr
    clone, rlhf = read_summary(sft), read_summary(run)
    assert clone["eval_return_mean"] < 300
    assert rlhf["eval_return_mean"] >= 475
    assert rlhf["reward_model_test_accuracy"] > 0.9


def test_a_supervised_run_whose_manifest_points_outside_its_checkpoint_runs_no_code(tmp_path, sft):
    """algo.sft= loads through the trust rule (tests/test_untrusted.py): a component redirected outside
    ``components/``, to a pickle that would make a marker, is damage."""
    planted = tmp_path / "sft"
    shutil.copytree(sft, planted, ignore=shutil.ignore_patterns("run.lock"))
    marker = tmp_path / "ran"
    for checkpoint in (planted / "checkpoints").glob("checkpoint-*"):
        redirect(checkpoint, "policy_network", marker)
    proc = run_cli("deeprl.train", "algo=rlhf", "env=cartpole", f"algo.sft={planted}", *RLHF_TINY, *SMALL_NET,
                   f"hydra.run.dir={tmp_path / 'rlhf'}")
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert proc.stderr.startswith(f"deeprl: error: algo.sft: no checkpoint under {planted / 'checkpoints'} verifies")
    assert "the manifest puts component 'policy_network' at 'evil/" in proc.stderr
    assert not marker.exists() and not (tmp_path / "rlhf").exists()
