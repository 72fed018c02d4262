"""Greedy evaluation: a policy's episodes on the evaluation env (each copy's first), and the
:class:`Evaluator` that runs them during and at the end of a deep agent's training, confirms a solve
and writes the summary through the run."""

from __future__ import annotations

import time
from typing import Any, Callable

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type
from torchrl.modules import EGreedyModule

from deeprl.envs import frame_function
from deeprl.run.directory import Interrupted, Run


def episode_stats(data: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
    """Returns and lengths of the episodes that ended (terminated or truncated) in ``data``."""
    done = data["next", "done"].squeeze(-1)
    returns = data["next", "episode_reward"].squeeze(-1)[done]
    lengths = data["next", "step_count"].squeeze(-1)[done]
    return returns, lengths


def first_episode_returns(rollout: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
    """Each copy's return over its first episode in a rollout ``[copies, T]``, and the mask of the
    steps it took in it ``[copies, T]``: rewards up to and including the copy's first done; a copy
    that never finished contributes what it collected."""
    done = rollout["next", "done"].squeeze(-1)
    reward = rollout["next", "reward"].squeeze(-1)
    before_first_done = (done.cumsum(-1) - done.long()) == 0
    return (reward * before_first_done).sum(-1), before_first_done


class EvaluationEpsilon(TensorDictModuleBase):
    """``policy``'s action, replaced with probability ``epsilon`` at each step and copy by a uniformly random
    one from ``action_spec`` (``eval.epsilon``): Mnih et al. (2015) evaluate Atari agents so, with 0.05, as a
    greedy policy can stall a game for its whole time limit. TorchRL's ``EGreedyModule`` draws the random
    actions; it acts only under ``ExplorationType.RANDOM``, which is set around it alone, so that ``policy``
    itself still acts greedily."""

    def __init__(self, policy, action_spec, epsilon: float):
        super().__init__()
        self.policy, self.in_keys, self.out_keys = policy, policy.in_keys, policy.out_keys
        self.random_actions = EGreedyModule(action_spec, eps_init=epsilon, eps_end=epsilon, annealing_num_steps=1)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        tensordict = self.policy(tensordict)
        with set_exploration_type(ExplorationType.RANDOM):
            return self.random_actions(tensordict)


def evaluation_policy(policy, env: EnvBase, epsilon: float):
    """``policy`` as it acts in an evaluation: greedy, or with ``epsilon`` > 0, :class:`EvaluationEpsilon`."""
    return EvaluationEpsilon(policy, env.action_spec, epsilon) if epsilon > 0 else policy


class EvaluationStopped(Exception):
    """A signal asked the run to stop while an evaluation was stepping: it stopped at its next step."""


def _stop_when(stop_requested: Callable[[], bool] | None):
    """A rollout callback (TorchRL calls it after every step) that ends the rollout once ``stop_requested()``."""
    if stop_requested is None:
        return None

    def check(env, data) -> None:
        if stop_requested():
            raise EvaluationStopped

    return check


@torch.no_grad()
def first_episodes(env: EnvBase, policy, max_steps: int,
                   exploration: ExplorationType = ExplorationType.DETERMINISTIC,
                   stop_requested: Callable[[], bool] | None = None) -> tuple[TensorDictBase, torch.Tensor, torch.Tensor]:
    """One rollout of ``env``'s copies under ``policy`` until each has finished its first episode (or
    ``max_steps``): the rollout ``[copies, T]``, each copy's first-episode return ``[copies]`` and the
    mask of its first-episode steps ``[copies, T]``. A stochastic policy samples its actions with
    ``exploration=ExplorationType.RANDOM``. Once ``stop_requested()`` (a signal arrived), it raises
    :class:`EvaluationStopped` at the next step: an evaluation of a young Atari agent plays each game
    to ALE's 27,000-step limit, minutes that a scheduler's SIGKILL does not wait for."""
    with set_exploration_type(exploration):
        rollout = env.rollout(max_steps, policy, callback=_stop_when(stop_requested), break_when_any_done=False,
                              break_when_all_done=True)
    return (rollout, *first_episode_returns(rollout))


@torch.no_grad()
def evaluate_policy(env: EnvBase, policy, max_steps: int, first_episode: bool = False,
                    stop_requested: Callable[[], bool] | None = None):
    """Greedy returns of the first episode of each of ``env``'s batched copies.

    One copy per evaluation episode, all stepped together: ``episodes`` episodes cost one
    rollout of at most ``max_steps`` steps. Exploration modules are off (deterministic mode).
    With ``first_episode``, also returns copy 0's observations over its episode ``[T + 1, ...]``
    (from the reset to the last step), for a video. ``stop_requested``: :func:`first_episodes`.
    """
    rollout, returns, before_first_done = first_episodes(env, policy, max_steps, stop_requested=stop_requested)
    if not first_episode:
        return returns
    steps = int(before_first_done[0].sum())
    obs = torch.cat([rollout["observation"][0, :steps], rollout["next", "observation"][0, steps - 1:steps]])
    return returns, obs


class Evaluator:
    """Greedy evaluation during and at the end of a deep agent's training.

    Every ``eval.interval_frames`` frames: ``eval.episodes`` deterministic episodes on the
    separate eval env, logged as ``eval/episode_return``. "Solved" is a mean return of at
    least ``env.solved_return``, or, on a course MDP (``mdp``), a greedy policy that is optimal
    in every state (``eval/optimal_action_fraction``, ``eval/return_gap``, from the ``scorer`` the
    loop gives it). The first confirmed solve's wall-clock and frames are kept (``solve_seconds``,
    ``solve_frames``; :meth:`maybe_evaluate` says how a solve is confirmed), and so is the time
    spent evaluating (``eval_seconds``): the benchmark's time-to-solve comes from them.
    """

    def __init__(self, cfg: DictConfig, run: "Run", eval_env: EnvBase, policy, state: dict, device="cpu",
                 scorer=None, video: bool = True):
        self.cfg, self.run, self.env, self.policy, self.state, self.device = cfg, run, eval_env, policy, state, device
        self.acting = evaluation_policy(policy, eval_env, cfg.eval.get("epsilon", 0.0))  # what plays the episodes
        self.scorer = scorer  # scorer(run, policy, frames, device) -> {optimal_action_fraction, ...}: logs and returns
        for key, value in (("eval_seconds", 0.0), ("solve_seconds", None), ("solve_frames", None), ("unconfirmed_solves", 0)):
            state.setdefault(key, value)
        interval = cfg.eval.interval_frames
        self.next = (state["frames"] // interval + 1) * interval
        if run.resuming and state["solve_frames"] is not None and state["frames"] < cfg.total_frames:
            print(f"deeprl: this run first solved at {state['solve_frames']} frames; it trains on to "
                  f"total_frames={cfg.total_frames} (stop-on-solve acts on the first solve only)", flush=True)
        # Videos of an evaluation episode: at the end, and every eval.video_every evaluations.
        self.frame = frame_function(cfg.env, eval_env) if cfg.eval.video and video else None
        self.evaluations = 0
        self.max_steps = int(cfg.env.get("max_episode_steps", 10_000))
        self.last: float | None = None

    def _score(self, frames: int, video: bool = False) -> tuple[torch.Tensor, dict, bool]:
        video = video and self.frame is not None
        returns = evaluate_policy(self.env, self.acting, self.max_steps, first_episode=video, stop_requested=self._signalled)
        if video:
            returns, obs = returns
            obs = obs[:: -(-len(obs) // 150)].cpu()  # at most 150 frames drawn
            self.run.log_video("eval/video", [self.frame(o) for o in obs], frames)
        self.run.log({"eval/episode_return": returns.mean()}, frames)
        if self.scorer is None:
            solved_return = self.cfg.env.solved_return
            return returns, {}, solved_return is not None and bool(returns.mean() >= solved_return)
        course = self.scorer(self.run, self.policy, frames, self.device)
        return returns, course, course["optimal_action_fraction"] == 1.0

    def _signalled(self) -> bool:
        """A SIGINT or SIGTERM has asked the run to stop (TorchRL's StopOnSignal, ``run.stop``)."""
        return self.run.stop is not None and self.run.stop.requested

    def maybe_evaluate(self, frames: int) -> bool:
        """Evaluate if an interval has passed (logs ``eval/*``, records and prints the run's first
        confirmed solve); True when training should stop: this evaluation is the run's first solve,
        confirmed, and ``eval.stop_on_solve`` is on.

        A solve is confirmed by a second evaluation on fresh episodes, at once: the first evaluation
        to pass is selected on its noise (20 episodes of a policy that solves on average half the time
        pass about half the time), so a run stopped there can score below the bar on its final fresh
        episodes. Both must pass; ``unconfirmed_solves`` counts the first ones that did not hold up.
        A course MDP's solve (the greedy policy is optimal in every state) is exact and needs none.

        A signal during an evaluation stops it at its next step (what it had not finished is not logged), and the caller
        sees the signal in ``run.stop``: it checkpoints the batch and stops."""
        try:
            return self._evaluate(frames)
        except EvaluationStopped:
            return False

    def _evaluate(self, frames: int) -> bool:
        if frames < self.next:
            return False
        self.next += self.cfg.eval.interval_frames
        self.evaluations += 1
        start = time.monotonic()
        every = self.cfg.eval.video_every
        returns, _, solved = self._score(frames, video=every > 0 and self.evaluations % every == 0)
        self.last = returns.mean().item()
        if solved and self.state["solve_frames"] is None and self.scorer is None:
            confirming, _, solved = self._score(frames)
            if not solved:
                self.state["unconfirmed_solves"] += 1
                print(f"deeprl: an evaluation at {frames} frames reached the solved return ({self.last:.2f}); "
                      f"a second one on fresh episodes did not ({confirming.mean().item():.2f}): training goes on", flush=True)
            self.last = confirming.mean().item()
        self.state["eval_seconds"] += time.monotonic() - start
        if not solved or self.state["solve_frames"] is not None:
            return False  # stop-on-solve acts on a run's first solve only: a resumed solved run trains on
        self.state["solve_seconds"] = round(self.run.wall_seconds(), 3)
        self.state["solve_frames"] = frames
        self.state["solve_eval_seconds"] = round(self.state["eval_seconds"], 3)
        print(f"deeprl: solved at {frames} frames, confirmed on fresh episodes (eval return {self.last:.2f})", flush=True)
        return bool(self.cfg.eval.stop_on_solve)

    def finish(self, frames: int, stopped_on_solve: bool, **extra: Any) -> dict:
        """The final evaluation on fresh episodes, and ``summary.json``. A signal during it stops it at
        its next step, with :class:`~deeprl.run.directory.Interrupted`: the training is in the last checkpoint, and
        ``resume=`` runs the final evaluation again."""
        try:
            returns, course, solved = self._score(frames, video=True)
        except EvaluationStopped:
            raise Interrupted(self.run.stop.signal_name, frames, self.run.dir) from None
        if self.scorer is not None:
            print(f"greedy policy: optimal in {100 * course['optimal_action_fraction']:.0f}% of states; "
                  f"return gap to value iteration {course['return_gap']}")
        timing = {k: self.state.get(k) for k in ("solve_seconds", "solve_frames", "solve_eval_seconds", "unconfirmed_solves")}
        return self.run.finish(
            frames, returns, solved=solved if self.scorer is not None else None,
            updates=self.state["updates"], episodes=self.state["episodes"], stopped_on_solve=stopped_on_solve,
            eval_seconds=round(self.state["eval_seconds"], 3), **timing, **course, **extra,
        )
