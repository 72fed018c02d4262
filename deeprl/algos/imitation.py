"""Imitation: learn to copy an expert (*Module 4: Reinforcement Learning*, 4.7, "Apprenticeship /
Imitation Learning": watch an expert and copy its behaviour; it "cannot do better than the expert"
and "cannot adapt to new situations").

* ``behaviour_cloning``: supervised learning on the expert's (observation, action) pairs D. The
  clone pi_theta(a | o) is the run's network over the observation, one logit per action, fitted by
  the cross-entropy

      L(theta) = -1/|D| sum_{(o, a) in D} log pi_theta(a | o)

  and it acts greedily, argmax_a pi_theta(a | o). It learns what the expert did where the expert went.
  Where its own mistakes take it, it has no data, and the mistakes compound.
* ``dagger`` (Ross, Gordon & Bagnell, 2011, Dataset Aggregation), beyond the decks: one answer to their "cannot adapt".
  Iteration i runs the mixture policy for ``algo.episodes`` episodes: the expert's action with
  probability beta_i = beta^i, the clone's otherwise. It labels every state visited with the expert's
  action, adds the labels to D and fits the clone on all of D again. The states the clone reaches
  get labels, so its mistakes stop compounding.

The expert (``algo.expert``) is value iteration's policy on a course MDP (``optimal``), or a finished
run's greedy policy (its directory). The demonstrations are ``algo.expert_episodes`` episodes
recorded from it at the start, or a directory that ``python -m deeprl.evaluate RUN --record`` wrote
(``algo.demonstrations``; the format is in :mod:`deeprl.algos.experts`). D is kept in the run
directory (``dataset/``, the same format), so a resumed DAgger run goes on from its labels.

TensorBoard, per fit (``behaviour_cloning``: its one fit; ``dagger``: one per iteration, iteration 0
being behaviour cloning): ``train/loss`` and ``train/accuracy`` on D, ``train/dataset_size``, and
(dagger) ``train/expert_agreement``, the share of the states the mixture visited where the clone
already acts as the expert would. The clone's ``eval/episode_return`` is on the frames axis;
``summary.json`` has the expert's return on the final evaluation's episodes (``expert_return_mean``): the
eval env is seeded alike for the expert and for the clone's final evaluation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torchrl.modules import ProbabilisticActor

from deeprl.algos.contract import OwnLoopAlgorithm
from deeprl.algos.experts import DEMONSTRATIONS, absolute_path, expert_policy, load_demonstrations, record, save_demonstrations
from deeprl.config import resolve_device
from deeprl.envs import env_kwargs, make_env
from deeprl.nets import build_network
from deeprl.nets.actor_critic import categorical, greedy_policy
from deeprl.run.evaluator import Evaluator, evaluate_policy, first_episodes
from deeprl.tabular.runs import course_scorer

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig
    from tensordict import TensorDictBase

    from deeprl.config.files import Trust

DATASET = "dataset"  # D, in the run directory


def action_index(action: torch.Tensor) -> torch.Tensor:
    """An action as its index (one-hot actions, as CartPole takes them, are argmaxed)."""
    return action.argmax(-1) if action.is_floating_point() or action.ndim > 1 else action.long()


def cross_entropy_fit(net, optimizer, observations: torch.Tensor, actions: torch.Tensor, updates: int,
                      batch_size: int, generator: torch.Generator) -> tuple[float, float]:
    """Fit ``net`` (observation -> logits) to the labels by ``updates`` gradient steps on minibatches
    drawn uniformly from D, each on L = -mean log softmax(net(o))[a]; returns the loss and the accuracy
    on all of D after the fit. A number of steps, not of passes: DAgger's D grows every iteration."""
    n = observations.shape[0]
    for _ in range(updates):
        rows = torch.randint(n, (min(batch_size, n),), generator=generator).to(observations.device)
        logits = net(observations[rows])
        loss = -torch.log_softmax(logits, -1).gather(-1, actions[rows, None]).mean()  # -log pi(a | o)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
    with torch.no_grad():
        logits = net(observations)
        loss = -torch.log_softmax(logits, -1).gather(-1, actions[:, None]).mean()
        accuracy = (logits.argmax(-1) == actions).double().mean()
    return float(loss), float(accuracy)


class Mixture:
    """DAgger's behaviour policy: each copy takes the expert's action with probability ``beta``, the
    clone's otherwise, and every step records the expert's action as its label (``expert_action``)."""

    def __init__(self, expert, clone, beta: float, generator: torch.Generator):
        self.expert, self.clone, self.beta, self.generator = expert, clone, beta, generator

    def __call__(self, td: TensorDictBase) -> TensorDictBase:
        label = self.expert(td.clone())["action"]
        td = self.clone(td)
        expert_acts = torch.rand(td.shape, generator=self.generator) < self.beta
        td["expert_action"] = label
        td["action"] = torch.where(expert_acts.reshape(-1, *[1] * (label.ndim - 1)).to(td.device), label, td["action"])
        return td


class BehaviourCloning(OwnLoopAlgorithm):

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        obs_shape = env.observation_spec["observation"].shape[env.batch_dims:]
        self.net = build_network(cfg.network if network is None else network, obs_shape, spec.space.n,
                                 "policy network").to(resolve_device(cfg.device))
        actor = ProbabilisticActor(TensorDictModule(self.net, in_keys=["observation"], out_keys=["logits"]),
                                   in_keys=["logits"], distribution_class=categorical("auto", spec), spec=spec)
        self.clone = greedy_policy(actor, spec)
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=cfg.algo.lr)
        self.expert = None  # read_inputs: the expert (on the training env) and D0 when the config names it
        self.given: TensorDictBase | None = None

    def read_inputs(self, env, trust: Trust) -> None:
        """The expert, and the demonstrations ``algo.demonstrations`` names, each checked against the env."""
        algo = self.cfg.algo
        self.expert = expert_policy(self.cfg, env, algo.expert, trust)
        if algo.demonstrations is not None and not self.cfg.get("resume"):  # a resumed run has D in its dataset/
            self.given = load_demonstrations(absolute_path(self.cfg, "algo.demonstrations"), env,
                                             load_unverified=trust.unverified)

    def checkpoint_components(self) -> dict:
        return {"policy_network": self.net, "optimizer": self.optimizer}

    def eval_policy(self):
        return self.clone

    def eval_components(self) -> dict:
        return {"policy_network": self.net}

    def demonstrations(self, run, env, expert) -> TensorDictBase:
        """D0: the demonstrations given, or those recorded from the expert now (saved in the run directory)."""
        cfg, algo = self.cfg, self.cfg.algo
        if self.given is not None:
            return self.given
        recorder = make_env(cfg.env.name, algo.expert_episodes, env.device, seed=cfg.seed + 1, **env_kwargs(cfg.env))
        demonstrations = record(recorder, expert, int(cfg.env.max_episode_steps))
        save_demonstrations(demonstrations, run.dir / DEMONSTRATIONS)
        return demonstrations

    def fit(self, run, dataset: TensorDictBase, step: int, generator, **scalars) -> None:
        """Fit the clone on D and log the fit at ``step``."""
        algo = self.cfg.algo
        observations = dataset["observation"].to(next(self.net.parameters()).device).float()
        labels = action_index(dataset["action"]).to(observations.device)
        loss, accuracy = cross_entropy_fit(self.net, self.optimizer, observations, labels, algo.updates,
                                           algo.batch_size, generator)
        run.log({"train/loss": loss, "train/accuracy": accuracy, "train/dataset_size": dataset.shape[0], **scalars}, step)

    def iterate(self, run, env, expert, dataset, state, evaluator, generator) -> TensorDictBase:
        """What follows the first fit (behaviour cloning: nothing); returns D."""
        return dataset

    def learn(self, run, env, eval_env) -> dict:
        cfg, expert = self.cfg, self.expert
        state = run.register_and_restore({"frames": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0},
                                         policy_network=self.net, optimizer=self.optimizer)
        run.open_logger(state["frames"])
        generator = torch.Generator().manual_seed(cfg.seed)
        evaluator = Evaluator(cfg, run, eval_env, self.clone, state, scorer=course_scorer(cfg), video=False)
        if run.resuming and (run.dir / DATASET).is_dir():
            dataset = load_demonstrations(run.dir / DATASET, env, key="resume", load_unverified=run.trust.unverified)
        else:
            dataset = self.demonstrations(run, env, expert).select("observation", "action", "episode")
            state["episodes"] += int(dataset["episode"].max()) + 1
            state["frames"] += 0 if self.cfg.algo.demonstrations is not None else dataset.shape[0]  # recorded here
            self.fit(run, dataset, 0, generator)
            save_demonstrations(dataset, run.dir / DATASET)
            run.save_checkpoint(state, force=True)
        dataset = self.iterate(run, env, expert, dataset, state, evaluator, generator)
        run.save_checkpoint(state, force=True)
        # The expert and the clone's final evaluation play the same episodes: the eval env seeded alike for
        # each (the same starts and the same random draws, so a clone that acts as the expert scores as it)
        final_seed = cfg.seed + cfg.eval.seed_offset + cfg.eval.episodes  # past the seeds of the copies' first episodes
        eval_env.set_seed(final_seed)
        expert_returns = evaluate_policy(eval_env, expert, int(cfg.env.max_episode_steps))
        print(f"expert: mean return {expert_returns.double().mean():.2f} over {expert_returns.numel()} episodes")
        eval_env.set_seed(final_seed)
        return evaluator.finish(state["frames"], stopped_on_solve=False, dataset_size=int(dataset.shape[0]),
                                expert_return_mean=float(expert_returns.double().mean()))


class DAgger(BehaviourCloning):

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return f"{cfg.algo.iterations} iterations x {cfg.algo.episodes} episodes"

    @classmethod
    def make_train_env(cls, cfg: DictConfig, num_envs: int | None = None, seed: int | None = None):
        """One copy per episode of an iteration: the mixture's episodes run in one rollout."""
        return super().make_train_env(cfg, num_envs or cfg.algo.episodes, seed)

    def start_afresh(self) -> None:
        """The clone's weights initialised anew (each layer's own ``reset_parameters``, from the seeded
        torch generator) and its optimizer's moments cleared, in place: the checkpoint holds the same objects."""
        for module in self.net.modules():
            if module is not self.net and hasattr(module, "reset_parameters"):
                module.reset_parameters()
        self.optimizer.state.clear()

    def iterate(self, run, env, expert, dataset, state, evaluator, generator) -> TensorDictBase:
        algo = self.cfg.algo
        while state["updates"] < algo.iterations:
            i = state["updates"] + 1
            mixture = Mixture(expert, self.clone, algo.beta ** i, generator)
            rollout, _, steps = first_episodes(env, mixture, int(self.cfg.env.max_episode_steps))
            visited = rollout[steps].cpu()  # each copy's first episode
            agreement = action_index(self.clone(visited.clone())["action"]) == action_index(visited["expert_action"])
            labelled = TensorDict({"observation": visited["observation"], "action": visited["expert_action"],
                                   "episode": torch.full(visited.shape, -i, dtype=torch.long)},  # iteration i's: -i
                                  batch_size=visited.shape)
            dataset = torch.cat([dataset, labelled])
            state["frames"] += rollout.numel()
            state["episodes"] += algo.episodes
            state["updates"] = i
            if algo.refit:  # a resumed run from before the key has it false (deeprl.train fills it in)
                self.start_afresh()
            self.fit(run, dataset, i, generator, **{"train/expert_agreement": agreement.double().mean()})
            save_demonstrations(dataset, run.dir / DATASET)
            evaluator.maybe_evaluate(state["frames"])
            run.save_checkpoint(state)
        return dataset
