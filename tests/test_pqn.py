"""PQN: its Q(lambda) targets by hand (TorchRL's TD(lambda) is their oracle in test_oracles.py), the
regression, epsilon's schedule, LayerNorm in the networks, and from the CLI, on CartPole and a pixel game."""

import pytest
import torch
from conftest import assert_solves, read_summary, run_cli, scalars
from tensordict import TensorDict

from deeprl.algos.pqn import q_lambda_returns
from deeprl.nets import MLP, MinAtarCNN

PQN_TINY = ["total_frames=512", "env.num_envs=4", "algo.frames_per_batch=64", "algo.minibatch_size=32",
            "eval.episodes=2", "eval.interval_frames=256", "checkpoint.interval_frames=256", "eval.stop_on_solve=false",
            "eval.video=false", "progress=lines", "network.layer_norm=true", "algo.eps_decay=1.0"]


def test_q_lambda_targets_by_hand():
    """Three steps, gamma 0.5, lambda 0.5, V(s') = [2, 4, 8]; the episode is cut (truncated) after step 0.
    G_2 = 1 + 0.5 * 8 = 5 (the rollout's end bootstraps); G_1 = 1 + 0.5 (0.5 * 4 + 0.5 * 5) = 3.25;
    G_0 = 1 + 0.5 * 2 = 2 (the episode ended: no G_1). Terminated at step 2 instead: G_2 = 1 and
    G_1 = 1 + 0.5 (0.5 * 4 + 0.5 * 1) = 2.25."""
    reward = torch.ones(1, 3, 1)
    value = torch.tensor([2.0, 4.0, 8.0]).reshape(1, 3, 1)
    done = torch.tensor([True, False, False]).reshape(1, 3, 1)
    never = torch.zeros(1, 3, 1, dtype=torch.bool)
    assert q_lambda_returns(reward, value, never, done, 0.5, 0.5).flatten().tolist() == [2.0, 3.25, 5.0]
    terminated = torch.tensor([False, False, True]).reshape(1, 3, 1)
    assert q_lambda_returns(reward, value, terminated, done | terminated, 0.5, 0.5).flatten().tolist() == [2.0, 2.25, 1.0]


def _agent(*overrides):
    from deeprl.algos import catalogue
    from deeprl.algos.pqn import PQN
    from deeprl.config.composition import compose

    cfg = compose(["algo=pqn", "env=cartpole", "env.num_envs=4", "network.hidden_sizes=[16]", *overrides], catalogue())
    env, _ = PQN.make_envs(cfg)
    return PQN(cfg, env), env


def test_the_loss_is_half_the_squared_error_to_the_targets_and_epsilon_falls_over_its_share_of_the_budget():
    agent, env = _agent("algo.eps_start=1.0", "algo.eps_end=0.1", "algo.eps_decay=0.5")
    data = env.rollout(8, agent.actor, break_when_any_done=False)
    agent.advantages(data)
    batch = data.reshape(-1)
    q = agent.q_network(batch["observation"]).gather(-1, batch["action"].argmax(-1, keepdim=True))
    assert agent.losses(batch).terms["td"].item() == pytest.approx((0.5 * (q - batch["value_target"]).square().mean()).item())
    for fraction, eps in ((0.0, 1.0), (0.25, 0.55), (0.5, 0.1), (0.9, 0.1)):
        agent.set_progress(fraction)
        assert agent.exploration.eps.item() == pytest.approx(eps)
    assert agent.critic is None  # no critic, no target network: only the Q-network is learnt
    assert set(agent.checkpoint_components()) == {"actor", "optimizer"}


def test_layer_norm_is_a_network_key_that_leaves_the_default_networks_as_they_were():
    plain, normed = MLP((4,), 2, (8, 8)), MLP((4,), 2, (8, 8), layer_norm=True)
    assert not any(isinstance(m, torch.nn.LayerNorm) for m in plain.modules())
    assert sum(isinstance(m, torch.nn.LayerNorm) for m in normed.modules()) == 2
    assert [k for k in plain.state_dict()] == ["layers.1.weight", "layers.1.bias", "layers.3.weight", "layers.3.bias",
                                              "layers.5.weight", "layers.5.bias"]  # old checkpoints still load
    cnn = MinAtarCNN((4, 10, 10), 3, layer_norm=True)
    assert sum(isinstance(m, torch.nn.LayerNorm) for m in cnn.modules()) == 2
    assert cnn(torch.zeros(5, 4, 10, 10)).shape == (5, 3)


@pytest.mark.parametrize("env", ["cartpole", "breakout"])
def test_pqn_trains_from_the_cli_with_its_scalars(tmp_path, env):
    run = tmp_path / env
    net = ["network.hidden_sizes=[16]"] if env == "cartpole" else []
    proc = run_cli("deeprl.train", "algo=pqn", f"env={env}", *PQN_TINY, *net, f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["frames"] == 512
    logged = scalars(run)
    for tag in ("loss/td", "train/q_mean", "train/epsilon", "train/episode_return", "eval/episode_return"):
        assert tag in logged, tag
    eps = [v for _, v in logged["train/epsilon"]]
    assert eps[0] > eps[-1]
    proc = run_cli("deeprl.evaluate", str(run), "--episodes", "2")
    assert proc.returncode == 0, proc.stderr


def test_a_minibatch_that_does_not_divide_the_batch_is_one_line(tmp_path):
    proc = run_cli("deeprl.train", "algo=pqn", "env=cartpole", "algo.minibatch_size=100", f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 2
    assert proc.stderr == "deeprl: error: algo.minibatch_size: expected a divisor of algo.frames_per_batch (1024), got 100\n"


@pytest.mark.slow
def test_pqn_solves_cartpole_with_its_tuned_config(tmp_path):
    assert_solves("pqn", "cartpole", 1, tmp_path)


def test_the_greedy_policy_is_argmax_q():
    agent, _ = _agent()
    obs = torch.randn(50, 4)
    with torch.no_grad():
        action = agent.eval_policy()(TensorDict({"observation": obs}, [50]))["action"]
        assert torch.equal(action.argmax(-1), agent.q_network(obs).argmax(-1))
