"""Rainbow: each component's math by hand (C51's projection, the quantile loss, the dueling head, noisy
layers, proportional priorities and their importance weights), C51 against TorchRL's
DistributionalDQNLoss and the quantile loss against sb3-contrib's, and ``algo=rainbow`` from the CLI."""

import json

import pytest
import torch
from conftest import assert_solves, read_summary, require, run_cli, scalars, tiny_with
from tensordict import TensorDict
from torch import nn

from deeprl.algos.rainbow import c51_loss, c51_projection, pick, quantile_loss, with_noisy_layers
from deeprl.config import ConfigError
from deeprl.nets import MLP, MinAtarCNN
from deeprl.nets.heads import DistributionalQ
from deeprl.run.replay_priorities import ProportionalSampler

SUPPORT = torch.arange(5.0)  # atoms z = 0, 1, 2, 3, 4


def _huber(x, y):
    error = (y - x).abs()
    return torch.where(error < 1, 0.5 * error**2, error - 0.5)


def test_c51_projection_by_hand():
    one_hot = torch.eye(5)[2].expand(1, 5)  # all of p(s', a*) on z = 2
    # r + z = 2.5 falls halfway between atoms 2 and 3
    assert torch.allclose(c51_projection(torch.tensor([[0.5]]), torch.tensor([[1.0]]), one_hot, SUPPORT),
                          torch.tensor([[0, 0, 0.5, 0.5, 0]]))
    # terminated (discount 0): every atom moves to r = 1, exactly on atom 1, which takes all the mass
    uniform = torch.full((1, 5), 0.2)
    assert torch.allclose(c51_projection(torch.tensor([[1.0]]), torch.tensor([[0.0]]), uniform, SUPPORT),
                          torch.tensor([[0, 1.0, 0, 0, 0]]))
    # beyond the support: clipped to its last atom
    assert torch.allclose(c51_projection(torch.tensor([[10.0]]), torch.tensor([[1.0]]), uniform, SUPPORT),
                          torch.tensor([[0, 0, 0, 0, 1.0]]))
    # r = -1, discount 0.5: Tz = -1, -0.5, 0, 0.5, 1 -> clipped to 0, 0, 0, 0.5, 1
    assert torch.allclose(c51_projection(torch.tensor([[-1.0]]), torch.tensor([[0.5]]), uniform, SUPPORT),
                          torch.tensor([[0.7, 0.3, 0, 0, 0]]))
    logits = torch.randn(3, 5)
    target = torch.softmax(torch.randn(3, 5), -1)
    assert torch.allclose(c51_loss(logits, target), -(target * torch.log_softmax(logits, -1)).sum(-1))


def test_the_quantile_loss_by_hand():
    # theta = (0, 1) at tau = 1/4, 3/4; targets 0.5, 2: u_0j = 0.5, 2 (weight 1/4); u_1j = -0.5 (weight
    # |3/4 - 1|), 1 (weight 3/4); Huber 0.125, 1.5 | 0.125, 0.5
    loss = quantile_loss(torch.tensor([[0.0, 1.0]]), torch.tensor([[0.5, 2.0]]), _huber)
    expected = (0.25 * 0.125 + 0.25 * 1.5) / 2 + (0.25 * 0.125 + 0.75 * 0.5) / 2
    assert loss.item() == pytest.approx(expected)


def test_the_quantile_loss_against_sb3_contrib():
    require("bench")
    from sb3_contrib.common.utils import quantile_huber_loss

    quantiles, target = torch.randn(16, 7), torch.randn(16, 7) * 3
    assert quantile_loss(quantiles, target, _huber).mean().item() == pytest.approx(
        quantile_huber_loss(quantiles, target).item(), rel=1e-6)


class _Fixed(nn.Module):
    def __init__(self, out):
        super().__init__()
        self.out = nn.Parameter(torch.as_tensor(out, dtype=torch.float32))

    def forward(self, obs):
        return self.out.expand(obs.shape[0], -1)


def test_the_dueling_head_is_value_plus_centred_advantage():
    head = DistributionalQ(_Fixed([1.0, 1.0, 2.0, 6.0]), actions=3, atoms=1, kind="none", dueling=True)
    q = head(torch.zeros(2, 4))
    assert torch.allclose(q, torch.tensor([[-1.0, 0.0, 4.0]]).expand(2, 3))  # 1 + (1, 2, 6) - 3
    assert torch.allclose(q.mean(-1), torch.ones(2))  # V is the mean over actions
    # per atom with C51: V's logits (first 2) + each action's centred advantage logits
    out = torch.randn(2 + 3 * 2)
    head = DistributionalQ(_Fixed(out), actions=3, atoms=2, kind="c51", dueling=True, v_min=-1.0, v_max=1.0)
    advantage = out[2:].view(3, 2)
    logits = out[:2] + advantage - advantage.mean(0)
    assert torch.allclose(head.distribution(torch.zeros(1, 4))[0], logits)
    assert torch.allclose(head(torch.zeros(1, 4))[0], (logits.softmax(-1) * torch.tensor([-1.0, 1.0])).sum(-1))
    plain = DistributionalQ(_Fixed(torch.arange(6.0)), actions=3, atoms=2, kind="qr", dueling=False)
    assert torch.allclose(plain(torch.zeros(1, 4)), torch.tensor([[0.5, 2.5, 4.5]]))  # the quantiles' mean


def test_noisy_layers_replace_every_linear_layer_and_are_off_in_evaluation():
    from torchrl.envs import ExplorationType, set_exploration_type
    from torchrl.modules import NoisyLinear, reset_noise

    net = with_noisy_layers(MLP((4,), 2, hidden_sizes=(8, 8)), std=0.5)
    assert not [m for m in net.modules() if type(m) is nn.Linear]
    assert sum(isinstance(m, NoisyLinear) for m in net.modules()) == 3
    obs = torch.randn(5, 4)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        greedy = net(obs)
        mu_only = obs
        for layer in net.layers:
            mu_only = (mu_only @ layer.weight_mu.T + layer.bias_mu) if isinstance(layer, NoisyLinear) else layer(mu_only)
        assert torch.allclose(greedy, mu_only)  # evaluation: mu alone
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        noisy = net(obs)
        assert torch.equal(net(obs), noisy)  # the noise is fixed between resets
        net.apply(reset_noise)
        assert not torch.equal(net(obs), noisy) and not torch.allclose(noisy, greedy)
    cnn = with_noisy_layers(MinAtarCNN((4, 10, 10), 3), std=0.5)
    assert isinstance(cnn.conv[0], nn.Conv2d) and isinstance(cnn.head[0], NoisyLinear)
    with pytest.raises(ConfigError, match="algo.noisy: expected a network with torch.nn.Linear layers"):
        with_noisy_layers(nn.Sequential(nn.Flatten(), nn.Tanh()), std=0.5)


class _Storage:
    def __init__(self, n):
        self.n = n

    def __len__(self):
        return self.n


def test_proportional_priorities_and_their_importance_weights(tmp_path):
    torch.manual_seed(0)
    sampler = ProportionalSampler(8, alpha=1.0, beta=1.0, eps=0.0)
    sampler.extend(torch.arange(4))
    sampler.update_priority(torch.arange(4), torch.tensor([1.0, 1.0, 1.0, 5.0]))
    index, info = sampler.sample(_Storage(4), 40_000)
    share = (index == 3).float().mean().item()
    assert share == pytest.approx(5 / 8, abs=4 * (5 / 8 * 3 / 8 / 40_000) ** 0.5)  # P(i) = p_i / sum p
    weight = info["priority_weight"]
    assert torch.allclose(weight[index == 3], torch.tensor(0.2)) and torch.all(weight[index != 3] == 1)
    sampler.extend(torch.tensor([4]))  # a new transition: the largest priority so far
    assert sampler.scaled[4] == 5.0
    half = ProportionalSampler(8, alpha=0.5, beta=0.5, eps=0.0)
    half.extend(torch.arange(2))
    half.update_priority(torch.arange(2), torch.tensor([1.0, 16.0]))
    _, info = half.sample(_Storage(2), 1000)
    assert set(info["priority_weight"].tolist()) <= {1.0, 0.5}  # (p^alpha / min p^alpha)^-beta = 4^-0.5
    sampler.dumps(tmp_path / "s")
    loaded = ProportionalSampler(8, alpha=0.3, beta=0.3)
    loaded.loads(tmp_path / "s")
    assert torch.equal(loaded.scaled, sampler.scaled) and (loaded.alpha, loaded.max_priority) == (1.0, 5.0)
    assert json.loads((tmp_path / "s" / "sampler.json").read_text())["max_capacity"] == 8


def _agent(*overrides):
    from deeprl.algos import catalogue
    from deeprl.algos.rainbow import Rainbow
    from deeprl.config.composition import compose

    cfg = compose(["algo=rainbow", "env=cartpole", "env.num_envs=2", "network.hidden_sizes=[16]", "algo.v_min=0",
                   "algo.v_max=10", "algo.atoms=11", *overrides], catalogue())
    env, _ = Rainbow.make_envs(cfg)
    return Rainbow(cfg, env), env


def _transitions(env, n=64):
    torch.manual_seed(1)
    obs, next_obs = torch.randn(n, 4), torch.randn(n, 4)
    action = torch.stack([env.action_spec_unbatched.rand() for _ in range(n)])
    terminated = torch.rand(n, 1) < 0.3
    return TensorDict({"observation": obs, "action": action,
                       "next": {"observation": next_obs, "reward": torch.rand(n, 1) * 2, "terminated": terminated,
                                "done": terminated, "truncated": torch.zeros(n, 1, dtype=torch.bool)}}, batch_size=[n])


def test_c51_loss_equals_torchrls_distributional_dqn_loss():
    from torchrl.modules import DistributionalQValueActor
    from torchrl.objectives import DistributionalDQNLoss

    agent, env = _agent("algo.dueling=false", "algo.noisy=false", "algo.eps_start=0.1")  # TorchRL's is Double DQN
    with torch.no_grad():  # a target network that differs from the online one
        for p in agent.target_network.parameters():
            p.add_(torch.randn_like(p) * 0.3)
    batch = _transitions(env)
    ours, priority = agent.transition_losses(batch)

    class AtomsFirst(nn.Module):  # TorchRL's layout: [batch, atoms, actions]
        def __init__(self, q):
            super().__init__()
            self.q = q

        def forward(self, obs):
            return self.q.distribution(obs).transpose(-1, -2)

    actor = DistributionalQValueActor(AtomsFirst(agent.q_network), support=agent.q_network.support,
                                      in_keys=["observation"], spec=env.action_spec_unbatched)
    loss = DistributionalDQNLoss(actor, gamma=agent.algo.gamma, delay_value=True)
    for name, value in agent.target_network.state_dict().items():
        loss.target_value_network_params.set(tuple(f"module.0.module.q.{name}".split(".")), value.clone())
    theirs = batch.clone()
    their_loss = loss(theirs)["loss"]
    assert torch.allclose(ours, theirs["td_error"].squeeze(-1), atol=1e-5)
    assert torch.equal(priority, ours)  # C51's priority is its loss
    # and its gradients: the cross-entropy's, through the softmax over atoms, to the online network alone
    params = list(agent.q_network.parameters())
    mine = torch.autograd.grad(ours.mean(), params, retain_graph=True)
    reference = torch.autograd.grad(their_loss, params)
    assert any(g.abs().sum() > 0 for g in mine)
    for a, b in zip(mine, reference):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-5)


def test_an_update_weights_the_losses_by_importance_and_leaves_the_new_priorities():
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    agent, env = _agent("algo.noisy=false", "algo.eps_start=0.1", "algo.distributional=none", "algo.batch_size=16")
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(64), sampler=agent.replay_sampler(), batch_size=16,
                                    priority_key="td_error")
    buffer.extend(_transitions(env))
    buffer.update_priority(torch.arange(64), torch.linspace(0.1, 3.0, 64))
    sample = buffer.sample()
    weight = sample["priority_weight"]
    assert weight.max() <= 1.0 and weight.min() < 1.0
    with torch.no_grad():
        per, priority = agent.transition_losses(sample)
        q = agent.chosen(agent.q_network(sample["observation"]), sample["action"])
        assert torch.allclose(priority, (agent.td_target(sample) - q).abs())  # |TD error|
    scalars = agent.update(sample)
    assert scalars["loss/td"].item() == pytest.approx((per * weight).mean().item(), rel=1e-5)
    buffer.update_priority(sample["index"], sample["td_error"])  # what the off-policy loop does
    last = {}
    for i, p in zip(sample["index"].tolist(), priority.tolist()):
        last[i] = p  # a transition drawn twice keeps the later write
    for i, p in last.items():
        assert agent.sampler.scaled[i].item() == pytest.approx((p + agent.sampler.eps) ** 0.5, rel=1e-5)


RAINBOW_TINY = tiny_with("algo.v_min=0", "algo.v_max=50", "algo.atoms=21", "eval.video=false",
                         "checkpoint.interval_frames=256", "progress=off")
SMALL = "network.hidden_sizes=[16]"


def test_rainbow_trains_resumes_and_evaluates_from_the_cli(tmp_path):
    run = tmp_path / "rainbow"
    proc = run_cli("deeprl.train", "algo=rainbow", "env=cartpole", *RAINBOW_TINY, SMALL, f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    logged = scalars(run)
    beta = [v for _, v in logged["train/priority_beta"]]
    assert beta[0] < beta[-1] <= 1.0 and "train/noisy_sigma" in logged and "loss/td" in logged
    assert (run / "checkpoints").is_dir() and list(run.glob("checkpoints/*/components/*replay_buffer/sampler/*.memmap"))
    proc = run_cli("deeprl.train", "algo=rainbow", f"resume={run}", "total_frames=1024")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["frames"] == 1024
    proc = run_cli("deeprl.evaluate", str(run), "--episodes", "2")
    assert proc.returncode == 0, proc.stderr


@pytest.mark.slow  # the math of each is in the fast tier; these are end-to-end runs of the combinations
@pytest.mark.parametrize("env,overrides", [
    ("cartpole", ["algo.distributional=qr", "algo.dueling=false", "algo.prioritized=false", "algo.noisy=false",
                  "algo.eps_start=1.0", "algo.n_steps=1", SMALL]),  # QR-DQN
    ("cartpole", ["algo.distributional=none", "algo.noisy=false", "algo.eps_start=1.0", SMALL]),
    ("breakout", ["algo.atoms=11"]),
])
def test_each_combination_trains(tmp_path, env, overrides):
    run = tmp_path / "r"
    proc = run_cli("deeprl.train", "algo=rainbow", f"env={env}", *tiny_with(*overrides, base=RAINBOW_TINY),
                   f"hydra.run.dir={run}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run)["frames"] == 512


@pytest.mark.parametrize("overrides,message", [
    (["algo.v_min=5", "algo.v_max=5"], "algo.v_min: expected < algo.v_max (5.0), got 5.0"),
    (["algo.noisy=false"], "algo.eps_start: expected > 0 with algo.noisy=false (nothing else explores), got 0.0"),
    (["algo.distributional=iqn"], "algo.distributional: expected one of"),
])
def test_bad_rainbow_keys_are_one_line(tmp_path, overrides, message):
    proc = run_cli("deeprl.train", "algo=rainbow", *overrides, f"hydra.run.dir={tmp_path / 'r'}")
    assert proc.returncode == 2 and proc.stderr.startswith(f"deeprl: error: {message}"), proc.stderr
    assert len(proc.stderr.splitlines()) == 1


def test_pick_gathers_each_rows_action():
    dist = torch.arange(24.0).view(2, 3, 4)
    assert torch.equal(pick(dist, torch.tensor([2, 0])), torch.stack([dist[0, 2], dist[1, 0]]))


@pytest.mark.slow
def test_rainbow_solves_cartpole_with_its_tuned_config(tmp_path):
    assert_solves("rainbow", "cartpole", 1, tmp_path)
