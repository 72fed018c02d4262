"""k-armed bandit learners on the testbed (Bryan Pardo's *Reinforcement Learning*; Sutton & Barto ch. 2).

``algo.runs`` independent bandits (true values q*(a) ~ N(0, 1), or random walks when
``algo.stationary`` is false) are played for ``algo.steps`` pulls each, all runs in one tensor
op per step. TensorBoard: ``train/avg_reward`` and ``train/optimal_action`` per step (the two
curves of the deck), and a picture of run 0's estimates per arm beside the true values.
The summary's eval returns are each run's mean reward over the last 10% of its steps.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from deeprl.algos.contract import TabularAlgorithm
from deeprl.config import ConfigError
from deeprl.tabular.bandits import bandit_testbed
from deeprl.tabular.report import arms_figure
from deeprl.tabular.runs import Tables

if TYPE_CHECKING:
    from omegaconf import DictConfig


class Bandit(TabularAlgorithm):

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return f"{cfg.algo.runs} runs x {cfg.algo.steps} pulls ({cfg.algo.runs * cfg.algo.steps} frames)"


    def checkpoint_components(self) -> dict:
        return {}

    def eval_policy(self):
        raise ConfigError("run_dir: a bandit run is a testbed over many bandits; its curves are the result")

    def learn(self, run, env, eval_env) -> dict:
        algo = self.cfg.algo
        run.open_logger(0)
        result = bandit_testbed(
            epsilon=algo.epsilon, runs=algo.runs, steps=algo.steps, seed=self.cfg.seed, k=self.cfg.env.k,
            selection=algo.selection, step_size=algo.step_size, initial_value=algo.initial_value,
            temperature=algo.temperature, ucb_c=algo.ucb_c, stationary=algo.stationary, walk_std=algo.walk_std,
            keep_rewards=True,
        )
        every = max(1, algo.steps // 1000)  # at most 1000 points per curve
        for t in range(0, algo.steps, every):
            run.log({"train/avg_reward": result["avg_reward"][t], "train/optimal_action": result["optimal_action"][t]}, t + 1)
        run.log_figure("arms", arms_figure(result["estimates"][0], result["q_star"][0], result["counts"][0],
                                           f"run 0 after {algo.steps} pulls ({algo.selection})"), algo.steps)
        tables = Tables(estimates=result["estimates"], counts=result["counts"], q_star=result["q_star"])
        state = run.register_and_restore({"frames": algo.runs * algo.steps}, tables=tables)
        run.save_checkpoint(state, force=True)

        tail = max(1, algo.steps // 10)
        per_run = result["rewards"][:, -tail:].mean(-1)
        optimal = float(result["optimal_action"][-tail:].mean())
        shown = {"epsilon_greedy": f" (epsilon={algo.epsilon})", "softmax": f" (temperature={algo.temperature})",
                 "ucb": f" (c={algo.ucb_c})"}.get(algo.selection, "")  # the selection's own parameter
        print(f"{algo.selection}{shown} over {algo.runs} runs x {algo.steps} steps: "
              f"average reward {per_run.mean():.3f}, optimal action {100 * optimal:.1f}% (last {tail} steps)")
        return run.finish(algo.runs * algo.steps, per_run, solved=None, avg_reward_last=float(per_run.mean()),
                          optimal_action_last=optimal)
