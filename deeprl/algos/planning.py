"""Planning with a known model: value iteration (*CSE 478 Robot Autonomy: Reinforcement Learning*) and
policy iteration (*INFOB2KI Artificial Intelligence: Reinforcement learning*).

No experience is collected: the planner reads the MDP (P and R) and computes U* and pi*.
TensorBoard gets the utility of the start state and the largest change per sweep (value
iteration) or the number of states whose action changed per iteration (policy iteration),
on the sweep/iteration axis. The run ends like every tabular run: the greedy policy is
evaluated by sampling episodes, and the utilities are printed as the grid and drawn.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from deeprl.algos.contract import TabularAlgorithm
from deeprl.tabular.planning import policy_iteration, value_iteration
from deeprl.tabular.runs import Tables, course_envs, finish, run_mdp, table_policy

if TYPE_CHECKING:
    from omegaconf import DictConfig


class Planner(TabularAlgorithm):
    """The result is the checkpoint: U and pi, loadable by ``deeprl.evaluate``."""

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return "planning with the model (no frames: total_frames is not used)"

    @classmethod
    def make_envs(cls, cfg: DictConfig):
        return course_envs(cfg, train_envs=1)  # nothing is collected: one copy is enough

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = run_mdp(cfg)
        S = self.mdp.num_states
        self.tables = Tables(U=torch.zeros(S, dtype=torch.float64), policy=torch.zeros(S, dtype=torch.long))

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def eval_policy(self):
        return table_policy(self.tables.policy)

    def learn(self, run, env, eval_env) -> dict:
        start = self.mdp.start.to(self.mdp.P.dtype)
        run.open_logger(0)
        steps = 0

        def on_step(i, U, progress_value, tag):
            nonlocal steps
            steps = i
            run.log({"plan/start_value": (start * U).sum(), tag: progress_value}, i)

        U, policy, title = self.plan(on_step)
        self.tables.U.copy_(U)
        self.tables.policy.copy_(policy)
        state = run.register_and_restore({"frames": steps, "sweeps": steps}, tables=self.tables)  # rotation step: sweeps
        run.save_checkpoint(state, force=True)
        return finish(run, self.cfg, self.mdp, U, policy, 0, eval_env, title.format(steps=steps), sweeps=steps)


class ValueIteration(Planner):

    def plan(self, on_step):
        algo = self.cfg.algo
        U, policy = value_iteration(self.mdp, algo.gamma, tol=algo.tol, max_sweeps=algo.max_sweeps,
                                    on_sweep=lambda i, U, change: on_step(i, U, change, "plan/max_change"))
        return U, policy, "value iteration: U*(s) after {steps} sweeps"


class PolicyIteration(Planner):

    def plan(self, on_step):
        U, policy = policy_iteration(self.mdp, self.cfg.algo.gamma, max_iterations=self.cfg.algo.max_iterations,
                                     on_iteration=lambda i, U, changed: on_step(i, U, changed, "plan/policy_changes"))
        return U, policy, "policy iteration: U(s) after {steps} iterations"
