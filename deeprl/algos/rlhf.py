"""RLHF, reinforcement learning from human feedback, in the three steps *CSE 478 Robot Autonomy* draws
(Christiano et al., 2017; Ouyang et al., 2022; *Module 4: Reinforcement Learning* only names it, 4.8):

1. **A supervised policy** pi_sft from demonstrations: a ``behaviour_cloning`` run (``algo.sft``).
2. **A reward model** r_hat(s, a) from ranked comparisons. Segments of ``algo.segment_length`` steps
   are cut from episodes of pi_sft; a labeller compares two at a time and says which it prefers.
   The labeller is simulated, Boltzmann-rational in the true return R of each segment:

       P(A preferred to B) = sigmoid((R_A - R_B) / T),  T = ``algo.labeller_temperature`` (0: always the higher R)

   The model is Bradley-Terry's: with S_A = sum_{t in A} r_hat(s_t, a_t), P_hat(A > B) = sigmoid(S_A - S_B),
   and r_hat is fitted by the cross-entropy to the labels y:

       L = -mean[ y log sigmoid(S_A - S_B) + (1 - y) log sigmoid(S_B - S_A) ]

3. **PPO from the supervised policy against the reward model**: the actor starts as pi_sft, and
   PPO's advantages are computed from

       r_t = r_hat(s_t, a_t) - beta (log pi(a_t|s_t) - log pi_sft(a_t|s_t)),  beta = ``algo.kl_coef``

   where pi is the policy that collected the batch; the second term, summed, is a sample of the KL
   to pi_sft, which keeps the policy near what the reward model was fitted on.

Segments end early only where their episode terminates (a segment is never cut by a time limit),
so that on CartPole, whose true reward is +1 every step, a segment that reaches a failure has the
lower return: a constant r_hat is then identified, not only its differences, and it is positive.

One run does steps 2 and 3 (``prepare`` fits the reward model before the first batch); step 1 is
its own run. ``train/episode_return`` and ``eval/episode_return`` are the true return, logged
beside the reward model's: ``train/model_return`` (the r_hat summed over the batch's finished
episodes), ``train/model_reward`` (per step) and ``train/kl_to_sft``. The fit logs at frame 0
``reward_model/loss``, ``reward_model/train_accuracy`` and, on held-out comparisons from fresh
episodes, ``reward_model/test_accuracy`` (pairs whose true returns differ) and
``reward_model/return_correlation`` (Pearson's, S against R over the held-out segments);
``summary.json`` has them too.
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING

import torch
from omegaconf import OmegaConf
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs.utils import ExplorationType
from torchrl.modules import ProbabilisticActor

from deeprl.algos.experts import absolute_path, run_policy
from deeprl.algos.imitation import action_index
from deeprl.algos.ppo import PPO
from deeprl.config import ConfigError
from deeprl.config.files import run_config
from deeprl.envs import env_kwargs, make_env
from deeprl.nets import OneBatchDim, build_network
from deeprl.nets.actor_critic import categorical
from deeprl.run.evaluator import first_episodes

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig
    from tensordict import TensorDictBase

    from deeprl.config.files import Trust

POLICY_ALGORITHMS = ("behaviour_cloning", "dagger", "ppo", "a2c", "reinforce", "rlhf")  # their policies give logits


def segments(rollout: TensorDictBase, steps: torch.Tensor, count: int, length: int,
             generator: torch.Generator) -> dict[str, torch.Tensor]:
    """``count`` segments cut from each copy's first episode in ``rollout [copies, T]`` (``steps``: the
    mask of its steps): a copy drawn uniformly, a start drawn uniformly among those whose segment is
    not cut by the episode's truncation (a terminated episode: any step). Returns the segments'
    ``observation [count, length, ...]``, ``action`` (indices) and ``valid`` (the steps inside the
    episode) ``[count, length]``, and their true ``returns [count]``."""
    copies, horizon = steps.shape
    lengths = steps.sum(-1)  # [copies]
    terminated = (rollout["next", "terminated"].squeeze(-1) & steps).any(-1)
    last_start = torch.where(~terminated & (lengths >= length), lengths - length, lengths - 1)
    copy = torch.randint(copies, (count,), generator=generator)
    start = (torch.rand(count, generator=generator) * (last_start[copy] + 1)).long()
    times = start[:, None] + torch.arange(length)  # [count, length]
    valid = times < lengths[copy, None]
    times = times.clamp(max=horizon - 1)
    reward = rollout["next", "reward"].squeeze(-1)[copy[:, None], times]
    return {"observation": rollout["observation"][copy[:, None], times].float(),
            "action": action_index(rollout["action"][copy[:, None], times]),
            "valid": valid, "returns": (reward * valid).sum(-1)}


def preferences(return_a: torch.Tensor, return_b: torch.Tensor, temperature: float,
                generator: torch.Generator) -> torch.Tensor:
    """The simulated labeller's answers y (1: A preferred), Boltzmann-rational in the true returns:
    y ~ Bernoulli(sigmoid((R_A - R_B) / T)); with T = 0, y = 1 where R_A > R_B, 0 where less, 1/2 at a tie."""
    if temperature == 0:
        return (return_a > return_b).float() + 0.5 * (return_a == return_b).float()
    p = torch.sigmoid((return_a - return_b) / temperature)
    return torch.bernoulli(p, generator=generator)


def bradley_terry_loss(score_a: torch.Tensor, score_b: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
    """-mean[y log sigmoid(S_A - S_B) + (1 - y) log sigmoid(S_B - S_A)]: the cross-entropy of the labels
    under Bradley-Terry's P_hat(A > B) = exp S_A / (exp S_A + exp S_B)."""
    d = score_a - score_b
    return -(y * torch.nn.functional.logsigmoid(d) + (1 - y) * torch.nn.functional.logsigmoid(-d)).mean()


class RewardModel:
    """r_hat(s, a): a network over the observation with one output per action, read at the action taken."""

    def __init__(self, net):
        self.net = net

    def __call__(self, observation: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        """r_hat(s, a) for observations ``[..., *obs_shape]`` and action indices ``[...]``."""
        return self.net(observation).gather(-1, action[..., None]).squeeze(-1)

    def segment_returns(self, seg: dict[str, torch.Tensor]) -> torch.Tensor:
        """S = sum over a segment's steps of r_hat(s_t, a_t), ``[count]``."""
        return (self(seg["observation"], seg["action"]) * seg["valid"]).sum(-1)


def fit_reward_model(model: RewardModel, optimizer, train: tuple[dict, dict, torch.Tensor], updates: int,
                     generator: torch.Generator) -> float:
    """Fit r_hat on the labelled pairs ``(segments A, segments B, y)`` by ``updates`` Adam steps on
    minibatches of 64 pairs (a few hundred comparisons make a few minibatches); returns the loss on all
    of them after the fit."""
    a, b, y = train
    n = y.shape[0]
    for _ in range(updates):
        rows = torch.randint(n, (min(64, n),), generator=generator)
        pick = lambda seg: {k: v[rows] for k, v in seg.items()}  # noqa: E731
        loss = bradley_terry_loss(model.segment_returns(pick(a)), model.segment_returns(pick(b)), y[rows])
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
    with torch.no_grad():
        return float(bradley_terry_loss(model.segment_returns(a), model.segment_returns(b), y))


def agreement(model: RewardModel, a: dict, b: dict) -> float | None:
    """The share of pairs whose true returns differ where r_hat prefers the one with the higher return."""
    with torch.no_grad():
        strict = a["returns"] != b["returns"]
        if not strict.any():
            return None
        said = model.segment_returns(a) > model.segment_returns(b)
        return float((said == (a["returns"] > b["returns"]))[strict].double().mean())


def correlation(x: torch.Tensor, y: torch.Tensor) -> float | None:
    """Pearson's correlation of x and y (None where either is constant)."""
    x, y = x.double() - x.double().mean(), y.double() - y.double().mean()
    scale = (x.square().sum() * y.square().sum()).sqrt()
    return float((x * y).sum() / scale) if scale > 0 else None


def network_of(module) -> torch.nn.Module:
    """The network inside a policy's ``observation -> logits`` module (the on-policy actor wraps it)."""
    net = module.module
    if isinstance(net, nn.Sequential) and len(net) == 1:
        net = net[0]
    return net.net if isinstance(net, OneBatchDim) else net


class RLHF(PPO):


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.sft = copy.deepcopy(self.actor[0]).requires_grad_(False)  # pi_sft: observation -> logits, frozen
        obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
        device = next(self.actor.parameters()).device
        net = build_network(cfg.network if network is None else network, obs_shape, self.action_spec.space.n,
                            "reward model")
        self.reward_net = OneBatchDim(net, len(obs_shape)).to(device)
        self.reward_model = RewardModel(self.reward_net)
        self.fit: dict = {}
        self.running: torch.Tensor | None = None  # each copy's r_hat summed over its episode so far

    def checkpoint_components(self) -> dict:
        return {**super().checkpoint_components(), "sft_policy": self.sft, "reward_model": self.reward_net}

    def read_inputs(self, env, trust: Trust) -> None:
        """Step 1's policy into the actor and pi_sft (a resumed run has both in its own checkpoints)."""
        if not self.cfg.get("resume"):
            self.load_sft(env, trust)

    def prepare(self, run, env, state: dict) -> None:
        """Step 2: the reward model, fitted and scored."""
        if run.resuming:
            self.fit = state["reward_model"]
            return
        self.fit = state["reward_model"] = self.fit_reward_model(env)
        run.log({f"reward_model/{k}": v for k, v in self.fit.items()}, 0)
        print("reward model: " + ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"
                                           for k, v in self.fit.items()), flush=True)

    def load_sft(self, env, trust: Trust) -> None:
        absolute_path(self.cfg, "algo.sft")
        sft_config(self.cfg, trust)
        policy, sft_cfg = run_policy(self.cfg.algo.sft, env, trust_run_code=trust.run_code,
                                     load_unverified=trust.unverified, key="algo.sft")
        try:
            for target in (self.actor[0], self.sft):
                network_of(target).load_state_dict(network_of(policy[0]).state_dict())
        except RuntimeError as err:
            raise ConfigError(f"algo.sft: expected a policy network of this run's shape, got algo={sft_cfg.algo.name}'s "
                              f"({str(err).splitlines()[0]})") from None

    def sampler(self, spec):
        """pi_sft, mixed with uniform actions at ``algo.segment_epsilon``, as a sampling policy."""
        epsilon, n = self.cfg.algo.segment_epsilon, spec.space.n

        def mixed(logits: torch.Tensor) -> torch.Tensor:  # log((1 - eps) pi_sft + eps / n)
            return torch.logaddexp(torch.log_softmax(logits, -1) + torch.log1p(torch.tensor(-epsilon)),
                                   torch.tensor(epsilon / n).log().expand_as(logits))

        mixing = TensorDictModule(mixed, in_keys=["logits"], out_keys=["logits"])
        return ProbabilisticActor(TensorDictSequential(self.sft, mixing), in_keys=["logits"],
                                  distribution_class=categorical("auto", spec), spec=spec)

    def labelled_pairs(self, env, count: int, seed: int, generator) -> tuple[tuple[dict, dict, torch.Tensor], int]:
        """``count`` pairs of segments from ``algo.segment_episodes`` fresh episodes of the sampler with the
        labeller's answers, and the frames those episodes took."""
        cfg, algo = self.cfg, self.cfg.algo
        episodes = make_env(cfg.env.name, algo.segment_episodes, env.device, seed=seed, **env_kwargs(cfg.env))
        rollout, _, steps = first_episodes(episodes, self.sampler(env.action_spec_unbatched), int(cfg.env.max_episode_steps),
                                           ExplorationType.RANDOM)
        episodes.close()
        both = segments(rollout, steps, 2 * count, algo.segment_length, generator)
        a, b = ({k: v[half] for k, v in both.items()} for half in (slice(0, count), slice(count, None)))
        return (a, b, preferences(a["returns"], b["returns"], algo.labeller_temperature, generator)), int(steps.sum())

    def fit_reward_model(self, env) -> dict:
        cfg, algo = self.cfg, self.cfg.algo
        generator = torch.Generator().manual_seed(cfg.seed)
        train, train_frames = self.labelled_pairs(env, algo.comparisons, cfg.seed + 1, generator)
        (test_a, test_b, _), test_frames = self.labelled_pairs(env, algo.test_comparisons, cfg.seed + 2, generator)
        optimizer = torch.optim.Adam(self.reward_net.parameters(), lr=algo.reward_lr)
        loss = fit_reward_model(self.reward_model, optimizer, train, algo.reward_updates, generator)
        with torch.no_grad():
            scores = torch.cat([self.reward_model.segment_returns(s) for s in (test_a, test_b)])
        return {"loss": loss, "train_accuracy": agreement(self.reward_model, train[0], train[1]),
                "test_accuracy": agreement(self.reward_model, test_a, test_b),
                "return_correlation": correlation(scores, torch.cat([test_a["returns"], test_b["returns"]])),
                "comparisons": algo.comparisons, "segment_frames": train_frames + test_frames}

    def training_reward(self, data: TensorDictBase) -> torch.Tensor:
        """r_hat(s, a) - beta (log pi(a|s) - log pi_sft(a|s)), ``[envs, time, 1]``; r_hat and the KL sample
        are kept in ``data`` for :meth:`batch_scalars`."""
        with torch.no_grad():
            action = action_index(data["action"])
            model_reward = self.reward_model(data["observation"].float(), action)
            log_sft = torch.log_softmax(self.sft.module(data["observation"]), -1).gather(-1, action[..., None]).squeeze(-1)
            kl = data["action_log_prob"] - log_sft
        data.update({"model_reward": model_reward, "kl_to_sft": kl})
        return (model_reward - self.cfg.algo.kl_coef * kl)[..., None]

    def batch_scalars(self, data: TensorDictBase) -> dict:
        return {**super().batch_scalars(data), "train/model_reward": data["model_reward"].mean(),
                "train/kl_to_sft": data["kl_to_sft"].mean(), "train/model_return": self.model_return(data)}

    def model_return(self, data: TensorDictBase) -> torch.Tensor | None:
        """The mean r_hat return of the episodes that ended in the batch ``[envs, time]`` (each copy's sum
        carried from batch to batch); None where none ended."""
        reward, done = data["model_reward"], data["next", "done"].reshape(data.shape)
        running = self.running if self.running is not None else reward.new_zeros(reward.shape[:-1])
        ended = []
        for t in range(reward.shape[-1]):
            running = running + reward[..., t]
            ended.append(running[done[..., t]])
            running = running.where(~done[..., t], torch.zeros_like(running))
        self.running, ended = running, torch.cat(ended)
        return ended.mean() if ended.numel() else None

    def run_summary(self) -> dict:
        return {f"reward_model_{k}": v for k, v in self.fit.items()}


def sft_config(cfg: DictConfig, trust: Trust) -> DictConfig:
    """The supervised run's config, checked before anything is written: a run of a feed-forward
    policy with logits, on this env and network."""
    sft = run_config(cfg.algo.sft, trust_run_code=trust.run_code, key="algo.sft")
    if sft.algo.name not in POLICY_ALGORITHMS:
        raise ConfigError(f"algo.sft: expected a run of a policy with logits ({', '.join(POLICY_ALGORITHMS)}), "
                          f"got a run of algo={sft.algo.name}")
    if sft.env.name != cfg.env.name:
        raise ConfigError(f"algo.sft: expected a run on env={cfg.env.name}, got a run on env={sft.env.name}")
    ours, theirs = (OmegaConf.to_container(c.network, resolve=True) for c in (cfg, sft))
    if ours != theirs:
        raise ConfigError(f"network: expected the supervised run's network {theirs} (algo.sft), got {ours}")
    return sft
