"""What the policy-gradient family shares: the actor and critic from TorchRL parts, and the
on-policy loop (collect a batch from all env copies -> advantages from a TorchRL value
estimator -> epochs of minibatch gradient steps on a TorchRL loss -> log, evaluate, checkpoint).

Each algorithm (``reinforce.py``, ``a2c.py``, ``ppo.py``) builds its loss module and value
estimator and hands them to :func:`train_on_policy`; the difference between them is what they
build, not how the loop runs.

Termination vs truncation: the value estimators (GAE, TD(lambda)) bootstrap from
``("next", "state_value")`` unless ``("next", "terminated")``; a time-limit truncation keeps
its bootstrap (the env keeps the true last observation), and ``("next", "done")`` only cuts
the trajectory.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import Categorical as CategoricalSpec
from torchrl.modules import OneHotCategorical, ProbabilisticActor, ValueOperator
from torchrl.objectives.value import GAE, TD1Estimator

from deeprl.config import ConfigError, policy_acceleration, resolve_device
from deeprl.nets import ACTIVATIONS, OneBatchDim, build_network
from deeprl.run import Evaluator, Run, Session, make_adam

# ---- actor and critic ---------------------------------------------------------------------


def _distribution(name: str, action_spec):
    one_hot = not isinstance(action_spec, CategoricalSpec)
    if name == "auto":
        name = "one_hot_categorical" if one_hot else "categorical"
    if name == "categorical":
        if one_hot:
            raise ConfigError("algo.distribution: 'categorical' needs index actions; this env's actions are one-hot (use auto)")
        return torch.distributions.Categorical
    if name == "one_hot_categorical":
        if not one_hot:
            raise ConfigError("algo.distribution: 'one_hot_categorical' needs one-hot actions; this env's are indices (use auto)")
        return OneHotCategorical
    raise ConfigError(f"algo.distribution: expected auto, categorical or one_hot_categorical, got {name!r}")


class _Head(nn.Module):
    """A shared torso's features -> activation -> linear head."""

    def __init__(self, torso: nn.Module, features: int, outputs: int, activation: str):
        super().__init__()
        self.torso, self.act, self.head = torso, ACTIVATIONS[activation](), nn.Linear(features, outputs)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.act(self.torso(obs)))


def orthogonal_init(net: nn.Module, output_gain: float) -> None:
    """PPO's customary initialisation (Engstrom et al. 2020, "implementation matters"): orthogonal
    weights with gain sqrt(2) and zero biases for every hidden Linear/Conv2d, and ``output_gain`` for
    the last Linear (0.01 for the policy, so the first policy is near uniform; 1 for the critic)."""
    layers = [m for m in net.modules() if isinstance(m, (nn.Linear, nn.Conv2d))]
    for i, layer in enumerate(layers):
        last = i == len(layers) - 1 and isinstance(layer, nn.Linear)
        nn.init.orthogonal_(layer.weight, gain=output_gain if last else 2 ** 0.5)
        if layer.bias is not None:
            nn.init.zeros_(layer.bias)


def _network_specs(cfg: DictConfig, network) -> tuple[Any, Any]:
    """(actor spec, critic spec): a dict {"actor": ..., "critic": ...}, one spec for both, or the config."""
    if isinstance(network, dict) and ("actor" in network or "critic" in network):
        return network.get("actor", cfg.network), network.get("critic", cfg.network)
    spec = cfg.network if network is None else network
    if isinstance(spec, nn.Module):
        raise ConfigError("network: an actor-critic needs two networks; pass a class or factory, or "
                          "{'actor': module, 'critic': module}")
    return spec, spec


def make_actor_critic(cfg: DictConfig, env, network=None) -> tuple[ProbabilisticActor, ValueOperator]:
    """The stochastic policy (logits -> distribution over actions) and the state-value critic.

    Separate torsos by default (``network`` built twice: ``num_outputs`` = actions, then 1);
    with ``algo.shared_torso`` one torso with ``algo.torso_features`` outputs feeds two heads.
    """
    algo = cfg.algo
    device = resolve_device(cfg.device)
    obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
    action_spec = env.action_spec_unbatched
    num_actions = action_spec.space.n
    actor_spec, critic_spec = _network_specs(cfg, network)
    if algo.shared_torso:
        torso = build_network(actor_spec, obs_shape, algo.torso_features, "shared torso")
        activation = cfg.network.get("activation", "tanh") if isinstance(cfg.network, DictConfig) else "tanh"
        policy_net = _Head(torso, algo.torso_features, num_actions, activation)
        value_net = _Head(torso, algo.torso_features, 1, activation)
    else:
        policy_net = build_network(actor_spec, obs_shape, num_actions, "actor network")
        value_net = build_network(critic_spec, obs_shape, 1, "critic network")
    if algo.init == "orthogonal":
        for net, gain in ((value_net, 1.0), (policy_net, 0.01)):
            orthogonal_init(net, gain)
    policy_net, value_net = OneBatchDim(policy_net, len(obs_shape)), OneBatchDim(value_net, len(obs_shape))
    actor = ProbabilisticActor(
        TensorDictModule(policy_net, in_keys=["observation"], out_keys=["logits"]),
        in_keys=["logits"],
        distribution_class=_distribution(algo.distribution, action_spec),
        return_log_prob=True,  # the behaviour log-probabilities PPO's ratio needs
        spec=action_spec,
    ).to(device)
    critic = ValueOperator(value_net, in_keys=["observation"]).to(device)
    return actor, critic


def greedy_policy(actor: ProbabilisticActor, action_spec) -> TensorDictSequential:
    """The actor's most probable action, read off its logits without building the distribution
    (what ``ProbabilisticActor`` returns in deterministic mode, at a fraction of the cost): the
    evaluation loop's policy, where each step's overhead is the price."""
    logits_module = actor[0]  # observation -> logits
    one_hot = not isinstance(action_spec, CategoricalSpec)

    def most_probable(logits: torch.Tensor) -> torch.Tensor:
        best = logits.argmax(-1)
        action = nn.functional.one_hot(best, logits.shape[-1]) if one_hot else best
        return action.to(action_spec.dtype)

    return TensorDictSequential(logits_module, TensorDictModule(most_probable, in_keys=["logits"], out_keys=["action"]))


def advantage_estimator(algo: DictConfig, critic: ValueOperator, kind: str):
    """TorchRL's estimator of advantages and value targets: ``gae`` (GAE(lambda)) or ``nstep``
    (TD(1): discounted rewards to the end of the episode or of the rollout, bootstrapped from
    V there). Both bootstrap through truncation and the rollout's end, never through termination."""
    if kind == "gae":
        return GAE(gamma=algo.gamma, lmbda=algo.gae_lambda, value_network=critic, average_gae=False)
    return TD1Estimator(gamma=algo.gamma, value_network=critic)


def linear_anneal(algo: DictConfig, also: Callable[[float], None] | None = None):
    """``on_update`` that decays the learning rate linearly to 0 over the budget (``algo.anneal``);
    ``also(left)`` anneals something else by the same factor."""

    def anneal(optimizer: torch.optim.Optimizer, fraction: float) -> None:
        left = 1.0 - fraction if algo.anneal else 1.0
        for group in optimizer.param_groups:
            group["lr"] = algo.lr * left
        if also is not None:
            also(1.0 - fraction)

    return anneal


# ---- the on-policy loop -------------------------------------------------------------------


def train_on_policy(
    cfg: DictConfig,
    run: Run,
    env,
    eval_env,
    actor: ProbabilisticActor,
    critic: ValueOperator | None,
    loss_module,
    estimator,
    epochs: int,
    minibatches: int,
    loss_terms: dict[str, str],
    on_update: Callable[[torch.optim.Optimizer, float], None] | None = None,
    keep: Callable[[Any], torch.Tensor] | None = None,
    normalize_advantage: bool = False,
) -> dict:
    """Collect ``algo.frames_per_batch`` frames from all copies, compute advantages with
    ``estimator``, then ``epochs`` passes of ``minibatches`` gradient steps on ``loss_module``.

    ``loss_terms`` maps TensorBoard tags (``loss/policy`` ...) to the loss module's output keys;
    their sum is minimised. ``on_update(optimizer, progress_fraction)`` anneals (learning rate,
    clip); ``keep(batch)`` masks the steps that enter the loss (REINFORCE: complete episodes);
    ``normalize_advantage`` standardises the kept steps' advantages once per batch (PPO's loss
    does it per minibatch itself).
    """
    algo = cfg.algo
    device = resolve_device(cfg.device)
    optimizer = make_adam(loss_module.parameters(), lr=algo.lr, eps=1e-5)

    components = {"actor": actor, "optimizer": optimizer}
    if critic is not None:
        components["critic"] = critic
    state = run.checkpointing({"frames": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0}, **components)
    evaluator = Evaluator(cfg, run, eval_env, greedy_policy(actor, env.action_spec_unbatched), state, device)
    session = Session(cfg, run, env, state, evaluator)
    stopped_on_solve = False
    collector = None
    if session.remaining > 0:
        collector = Collector(
            env, actor, frames_per_batch=algo.frames_per_batch, total_frames=session.remaining,
            device=device, storing_device=device, auto_register_policy_transforms=False,
            **policy_acceleration(cfg),
        )
    params = list(loss_module.parameters())
    batches = iter(collector or ())
    while True:
        try:
            data = next(batches)
        except StopIteration:
            break
        except (ValueError, RuntimeError):  # a distribution refusing NaN logits, say
            stop_if_actor_not_finite(session, actor, env.reset(), "while collecting")
            raise
        session.collected(data)
        if on_update is not None:
            on_update(optimizer, min(1.0, state["frames"] / cfg.total_frames))

        # Advantages and value targets for the whole batch, [envs, time], before any update.
        with torch.no_grad():
            estimator(data)
        flat = data.reshape(-1)
        if keep is not None:
            flat = flat[keep(data).reshape(-1)]
        if normalize_advantage and flat.shape[0] > 1:
            adv = flat["advantage"]
            flat["advantage"] = (adv - adv.mean()) / adv.std().clamp_min(1e-8)
        sums = {tag: torch.zeros((), device=device) for tag in loss_terms}
        extra_sums: dict[str, torch.Tensor] = {}
        grad_norm = torch.zeros((), device=device)
        steps = 0
        for _ in range(epochs if flat.shape[0] else 0):  # REINFORCE: no complete episode yet
            order = torch.randperm(flat.shape[0], device=device)
            for chunk in order.chunk(minibatches):
                try:
                    out = loss_module(flat[chunk])
                except (ValueError, RuntimeError):
                    stop_if_actor_not_finite(session, actor, flat[chunk], "in the loss")
                    raise
                loss = sum(out[key] for key in loss_terms.values() if key in out.keys())
                optimizer.zero_grad(set_to_none=True)
                loss.backward()
                grad_norm += torch.nn.utils.clip_grad_norm_(params, algo.max_grad_norm)
                optimizer.step()
                steps += 1
                for tag, key in loss_terms.items():
                    if key in out.keys():
                        sums[tag] += out[key].detach()
                for key in ("kl_approx", "clip_fraction", "entropy"):
                    if key in out.keys():
                        extra_sums[key] = extra_sums.get(key, 0) + out[key].detach().mean()
        state["updates"] += steps
        collector.update_policy_weights_()

        # Logging: one sync per batch.
        mean = lambda total: total / steps if steps else None  # noqa: E731
        scalars = {tag: mean(value) for tag, value in sums.items()}
        scalars.update({
            **session.episode_scalars(data, updated=steps > 0),
            "train/grad_norm": mean(grad_norm),
            "train/lr": optimizer.param_groups[0]["lr"],
            "train/approx_kl": mean(extra_sums["kl_approx"]) if "kl_approx" in extra_sums else None,
            "train/clip_fraction": mean(extra_sums["clip_fraction"]) if "clip_fraction" in extra_sums else None,
            "train/explained_variance": _explained_variance(data) if critic is not None else None,
            "train/entropy": mean(extra_sums["entropy"]) if "entropy" in extra_sums else None,
        })
        session.log_batch(scalars)

        stopped_on_solve = session.end_batch()
        if stopped_on_solve:
            break
    session.close(collector)

    course = {}
    if evaluator.mdp is not None:
        course["action_probabilities"] = policy_picture(run, evaluator.mdp, actor, state["frames"], device)
    return evaluator.finish(state["frames"], stopped_on_solve, **course)


@torch.no_grad()
def stop_if_actor_not_finite(session: Session, actor: ProbabilisticActor, batch, where: str) -> None:
    """After an error in ``where``: if the actor's logits on ``batch`` are not finite, the run has
    diverged (torch's distributions refuse NaN logits with an error of their own); stop it so."""
    logits = actor[0](batch.select("observation").clone())["logits"]
    if not torch.isfinite(logits).all():
        session.stop_diverged(f"actor logits ({where})", float("nan"))


@torch.no_grad()
def policy_picture(run: Run, mdp, actor: ProbabilisticActor, frames: int, device) -> dict:
    """The course view of a policy-gradient agent: pi(a|s) in every state, drawn (``policy.png``
    and TensorBoard ``figures/policy``) and returned as {state: {action: probability}}."""
    from tensordict import TensorDict

    from deeprl.tabular.report import policy_figure

    S = mdp.num_states
    obs = TensorDict({"observation": torch.eye(S, device=device)}, batch_size=[S])
    probs = actor.get_dist(obs).probs.cpu()
    run.log_figure("policy", policy_figure(mdp, probs, f"{run.cfg.algo.name}: pi(a|s)"), frames)
    return {
        str(s): {a: round(float(p), 4) for a, p in zip(mdp.actions, row.tolist())}
        for s, row, t in zip(mdp.states, probs, mdp.terminal.tolist()) if not t
    }


def _explained_variance(data) -> torch.Tensor | None:
    """1 - Var(target - V) / Var(target) over the batch: how much of the returns the critic explains."""
    target, value = data.get("value_target", None), data.get("state_value", None)
    if target is None or value is None:
        return None
    var = target.var()
    return 1 - (target - value).var() / var if var > 0 else None


def make_eval_policy(cfg: DictConfig, env, network=None):
    actor, _ = make_actor_critic(cfg, env, network)
    return greedy_policy(actor, env.action_spec_unbatched), {"actor": actor}
