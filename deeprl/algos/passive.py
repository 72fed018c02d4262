"""Passive RL: evaluate a fixed policy from experience with DUE, ADP or TD(0) (*Module 4: Reinforcement Learning*, 4.3).

The policy (``algo.policy``) is the value-iteration optimum or uniformly random. All env copies
follow it in one batched rollout; the estimate is updated along the rollout's time axis and,
every ``algo.log_interval_frames``, compared with the exact U^pi (the linear solve):
``eval/utility_rmse`` and ``eval/utility_max_error`` in TensorBoard show how fast each method
learns, the course's DUE-vs-ADP-vs-TD comparison.

* ``due``: direct utility estimation, every-visit (or ``algo.first_visit``) Monte Carlo.
* ``adp``: count transitions, estimate P and R, solve the estimated MDP exactly.
* ``td0``: U(s) <- U(s) + alpha [r + gamma U(s') - U(s)] after every step.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import torch
from tensordict.nn import TensorDictModule

from deeprl.algos.contract import TabularAlgorithm
from deeprl.config import ConfigError
from deeprl.tabular.passive import ModelEstimate, adaptive_dynamic_programming, direct_utility_estimation
from deeprl.tabular.planning import policy_evaluation, value_iteration
from deeprl.tabular.report import utility_table, value_figure
from deeprl.tabular.runs import Tables, run_mdp, table_policy
from deeprl.tabular.td import td0_update

if TYPE_CHECKING:
    from omegaconf import DictConfig


class PassiveLearner(TabularAlgorithm):
    title: ClassVar[str]

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = run_mdp(cfg)

    def checkpoint_components(self) -> dict:
        return {}

    def eval_policy(self):
        raise ConfigError(f"run_dir: a {self.name} run evaluates a fixed policy; it has no learned policy to replay")

    def fixed_policy(self):
        """(the policy as a TorchRL module, its table: actions [S] or probabilities [S, A], its exact U^pi)."""
        mdp, gamma = self.mdp, self.cfg.algo.gamma
        if self.cfg.algo.policy == "optimal":
            _, table = value_iteration(mdp, gamma)
            policy = table_policy(table)
        else:
            table = mdp.uniform_policy()
            policy = TensorDictModule(UniformRandom(table, torch.Generator().manual_seed(self.cfg.seed)),
                                      in_keys=["state"], out_keys=["action"])
        return policy, table, policy_evaluation(mdp, table, gamma)

    def learn(self, run, env, eval_env) -> dict:
        cfg = self.cfg
        run.open_logger(0)
        policy, policy_table, U_true = self.fixed_policy()
        # ---- experience: every copy follows the policy for total_frames / num_envs steps ----
        steps = -(-cfg.total_frames // cfg.env.num_envs)
        rollout = env.rollout(steps, policy, break_when_any_done=False, break_when_all_done=False)
        U = self.estimate(run, rollout, policy_table, U_true)
        state = run.register_and_restore({"frames": rollout.numel()}, tables=Tables(U=torch.nan_to_num(U), U_true=U_true))
        run.save_checkpoint(state, force=True)
        return self.finish(run, rollout, U, U_true, policy_table)

    def estimate(self, run, rollout, policy_table, U_true):
        """The estimate along the rollout's time axis, scored against ``U_true`` every log interval."""
        cfg, algo, mdp = self.cfg, self.cfg.algo, self.mdp
        s, a, s_next = rollout["state"], rollout["action"], rollout["next", "state"]
        r = rollout["next", "reward"].squeeze(-1).double()
        terminated, ends = rollout["next", "terminated"].squeeze(-1), rollout["next", "done"].squeeze(-1)
        steps = s.shape[1]
        U = torch.zeros(mdp.num_states, dtype=torch.float64)
        model = ModelEstimate(mdp.num_states, mdp.num_actions)
        visits = torch.zeros(mdp.num_states, dtype=torch.float64)
        log_every = max(1, algo.log_interval_frames // cfg.env.num_envs)
        for t in range(steps):
            if self.name == "td0":
                visits.index_put_((s[:, t],), torch.ones_like(r[:, t]), accumulate=True)
                alpha = algo.alpha / visits[s[:, t]] ** algo.alpha_power if algo.alpha_schedule == "visits" else algo.alpha
                td0_update(U, s[:, t], r[:, t], s_next[:, t], alpha, algo.gamma, terminated[:, t])
            elif self.name == "adp":
                model.update(s[:, t], a[:, t], r[:, t], s_next[:, t], terminated[:, t])
            if (t + 1) % log_every == 0 or t + 1 == steps:
                if self.name == "due":
                    U, _ = direct_utility_estimation(s[:, : t + 1], r[:, : t + 1], ends[:, : t + 1], mdp.num_states,
                                                     algo.gamma, algo.first_visit)
                elif self.name == "adp":
                    U = adaptive_dynamic_programming(model, policy_table, algo.gamma, mdp.states, mdp.actions)
                seen = ~torch.isnan(U)
                err = (U - U_true)[seen]
                run.log({"eval/utility_rmse": err.pow(2).mean().sqrt(), "eval/utility_max_error": err.abs().max(),
                         "train/states_seen": seen.double().mean()}, (t + 1) * cfg.env.num_envs)
        return U

    def finish(self, run, rollout, U, U_true, policy_table) -> dict:
        mdp, frames = self.mdp, rollout.numel()
        title = f"{self.title}: U^pi(s) of the {self.cfg.algo.policy} policy from {frames} frames"
        arrows = policy_table if policy_table.ndim == 1 else None
        run.log_figure("values", value_figure(mdp, torch.nan_to_num(U), arrows, title), frames)
        print(f"{title}:\n{utility_table(mdp, torch.nan_to_num(U), arrows)}")
        print(f"exact U^pi:\n{utility_table(mdp, U_true)}")
        err = (U - U_true)[~torch.isnan(U)]
        returns, lengths = episode_returns(rollout)
        return run.finish(
            frames,
            returns,
            solved=bool(err.abs().max() < self.cfg.algo.solved_error) if err.numel() else False,
            utilities={str(st): (None if torch.isnan(u) else float(u)) for st, u in zip(mdp.states, U)},
            exact_utilities={str(st): float(u) for st, u in zip(mdp.states, U_true)},
            utility_rmse=float(err.pow(2).mean().sqrt()) if err.numel() else None,
            utility_max_error=float(err.abs().max()) if err.numel() else None,
            episodes=int(lengths.numel()),
        )


class UniformRandom:
    """The uniformly random policy's actions for a batch of states (a callable for TensorDictModule):
    ``probabilities [S, A]`` is uniform over each state's actions A(s)."""

    def __init__(self, probabilities, generator):
        self.probabilities, self.generator = probabilities, generator

    def __call__(self, state):
        return torch.multinomial(self.probabilities[state.reshape(-1).long()], 1, generator=self.generator).reshape(state.shape)


def episode_returns(rollout):
    """Returns of the policy's finished episodes; for a continuing task, each copy's running return."""
    done = rollout["next", "done"].squeeze(-1)
    if not done.any():
        return rollout["next", "episode_reward"][:, -1].squeeze(-1), done[:, 0][done[:, 0]]
    return rollout["next", "episode_reward"].squeeze(-1)[done], rollout["next", "step_count"].squeeze(-1)[done]


class DirectUtilityEstimation(PassiveLearner):
    title = "direct utility estimation"


class AdaptiveDynamicProgramming(PassiveLearner):
    title = "ADP"


class TD0(PassiveLearner):
    title = "TD(0)"
