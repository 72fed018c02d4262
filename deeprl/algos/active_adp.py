"""Active ADP: learn the model from experience, plan on it, and explore (*INFOB2KI*'s model-based
learning, made active with R&N's exploration function, R+ and N_e, which is beyond the decks; *Module
4: Reinforcement Learning* teaches passive ADP only).

The agent knows the states and each state's actions, not P or R. It learns both from counts. The
estimates are P^(s' | s, a) = N(s, a, s') / N(s, a) and R^(s, a, s'), the mean reward seen on that
transition. Every ``algo.plan_every`` frames it plans on them, with optimism in the face of uncertainty:

    U+(s)    = max_a Q+(s, a)
    Q+(s, a) = R+                                                if N(s, a) < N_e
             = sum_s' P^(s' | s, a) [R^(s, a, s') + gamma U+(s')]  otherwise

R+ is ``algo.optimistic_value``. Left null, it is the largest reward seen so far, as if paid on every
step: r_max / (1 - gamma), or r_max times the episode's steps when gamma = 1. N_e is
``algo.min_tries``. Then it acts greedily on Q+, which tries every action N_e times before judging it.
The same plan without the optimism (an untried action leads nowhere and is worth 0) is the greedy
policy that evaluation runs. Terminations are counted into an absorbing END state
(``deeprl.tabular.passive.ModelEstimate``, the passive ADP's model).

All env copies act at once and every transition is counted. TensorBoard: ``train/episode_return``,
``train/untried_fraction`` (actions of A(s) tried fewer than N_e times), ``plan/start_value`` (the
greedy plan's value of the start) and ``plan/sweeps``, and the course scores ``eval/optimal_action_fraction``
and ``eval/return_gap``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from deeprl.algos.contract import TabularAlgorithm
from deeprl.run.evaluator import Evaluator, episode_stats
from deeprl.run.session import Session
from deeprl.tabular.exploration import select_actions
from deeprl.tabular.passive import ModelEstimate
from deeprl.tabular.runs import CourseScorer, Tables, drawing_q_values, finish, run_mdp, table_policy

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig


def plan(model, allowed: torch.Tensor, gamma: float, optimistic: float | None = None, min_tries: int = 0,
         tol: float = 1e-8, max_sweeps: int = 1000) -> tuple[torch.Tensor, int]:
    """Value iteration on the learned model: ``(Q [S, A], sweeps)``.

    With ``optimistic`` (R+), an action tried fewer than ``min_tries`` times is worth R+ (the
    exploration function f(u, n)); without, the model's own estimate, where an untried action leads to
    END, worth 0. An action outside A(s) (``allowed`` False) is worth -inf. Stops when the largest change
    is below ``tol``, or after ``max_sweeps`` (an optimistic plan with gamma = 1 may never settle)."""
    S = model.S
    estimate = model.mdp(range(S), [str(a) for a in range(model.A)])  # the true states, and END (index S)
    untried = model.counts.sum(-1) < min_tries  # [S, A]
    U = torch.zeros(S + 1, dtype=model.counts.dtype)
    for sweep in range(1, max_sweeps + 1):
        Q = estimate.q_backup(U, gamma)[:S]
        if optimistic is not None:
            Q = torch.where(untried, torch.full_like(Q, optimistic), Q)
        Q = Q.masked_fill(~allowed, -torch.inf)
        new = torch.cat([Q.max(-1).values, U.new_zeros(1)])  # END is worth 0
        change = (new - U).abs().max().item()
        U = new
        if change < tol:
            break
    return Q, sweep


class ActiveADP(TabularAlgorithm):
    title = "active ADP"

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = mdp = run_mdp(cfg)
        S, A = mdp.num_states, mdp.num_actions
        self.model = ModelEstimate(S, A)
        # what a checkpoint holds: the counts, the rewards seen, and the last plans
        self.tables = Tables(counts=self.model.counts, reward_sums=self.model.reward_sums,
                             Q=torch.zeros(S, A, dtype=torch.float64), Q_plus=torch.zeros(S, A, dtype=torch.float64),
                             r_max=torch.zeros((), dtype=torch.float64))
        self.model.counts, self.model.reward_sums = self.tables.counts, self.tables.reward_sums  # one storage

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def eval_policy(self):
        return table_policy(self.tables.Q)

    def optimistic_value(self) -> float:
        """R+: the key, or the largest reward seen as if paid on every step."""
        algo = self.cfg.algo
        if algo.optimistic_value is not None:
            return float(algo.optimistic_value)
        steps = 1.0 / (1.0 - algo.gamma) if algo.gamma < 1 else float(self.cfg.env.max_episode_steps)
        return float(self.tables.r_max) * steps

    def replan(self) -> int:
        """Both plans on the current model; returns the sweeps of the greedy one."""
        algo, allowed = self.cfg.algo, self.mdp.available
        Q_plus, _ = plan(self.model, allowed, algo.gamma, self.optimistic_value(), algo.min_tries, algo.tol, algo.max_sweeps)
        Q, sweeps = plan(self.model, allowed, algo.gamma, tol=algo.tol, max_sweeps=algo.max_sweeps)
        self.tables.Q_plus.copy_(Q_plus)
        self.tables.Q.copy_(Q)
        return sweeps

    def learn(self, run, env, eval_env) -> dict:
        cfg, algo, mdp = self.cfg, self.cfg.algo, self.mdp
        state = run.register_and_restore({"frames": 0, "episodes": 0, "wall_seconds": 0.0}, tables=self.tables)
        evaluator = Evaluator(cfg, run, eval_env, self.eval_policy(), state,
                              scorer=CourseScorer(cfg, on_score=drawing_q_values(self.mdp, self.tables.Q, self.title)), video=False)
        session = Session.open(cfg, run, env, state, evaluator, frames_per_batch=env.batch_size[0])
        generator = torch.Generator().manual_seed(cfg.seed + state["frames"])  # ties among the greedy actions
        start = mdp.start.to(torch.float64)
        sweeps, next_plan, next_log = self.replan(), state["frames"], state["frames"] + algo.log_interval_frames
        returns_seen, lengths_seen = [], []
        td = env.reset()
        while state["frames"] < cfg.total_frames:
            if state["frames"] >= next_plan:
                sweeps, next_plan = self.replan(), next_plan + algo.plan_every
            s = td["state"]
            Q_plus = self.tables.Q_plus[s]  # greedy on the optimistic plan (greedy reads no counts)
            td["action"] = select_actions(Q_plus, torch.zeros_like(Q_plus), 1, "greedy", generator)
            td, next_root = env.step_and_maybe_reset(td)
            reward = td["next", "reward"].squeeze(-1).double()
            self.model.update(s, td["action"], reward, td["next", "state"], td["next", "terminated"].squeeze(-1))
            self.tables.r_max.copy_(torch.maximum(self.tables.r_max, reward.max()))
            session.collected(td)
            returns, lengths = episode_stats(td)
            returns_seen.append(returns), lengths_seen.append(lengths)
            if state["frames"] >= next_log or state["frames"] >= cfg.total_frames:
                next_log += algo.log_interval_frames
                allowed = mdp.available
                untried = (self.model.counts.sum(-1) < algo.min_tries) & allowed
                session.log_batch({
                    **session.count_episodes(torch.cat(returns_seen), torch.cat(lengths_seen)),
                    "train/untried_fraction": untried.sum() / allowed.sum(),
                    "plan/start_value": (start * self.tables.Q.max(-1).values).sum(), "plan/sweeps": sweeps,
                })
                returns_seen.clear(), lengths_seen.clear()
            td = next_root
            if session.end_batch():
                break
        self.replan()
        session.close(None)
        Q = self.tables.Q
        title = f"{self.title}: max_a Q(s, a) of the learned model after {state['frames']} frames"
        return finish(run, cfg, mdp, Q.max(-1).values, Q.argmax(-1), state["frames"], eval_env, title,
                      episodes=state["episodes"], optimistic_value=self.optimistic_value())
