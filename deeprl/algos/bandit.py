"""k-armed bandit learners on the testbed (Bryan Pardo's *Reinforcement Learning*; Sutton & Barto ch. 2).

``algo.runs`` independent bandits (true values q*(a) ~ N(0, 1), or random walks when
``algo.stationary`` is false) are played for ``algo.steps`` pulls each, all runs in one tensor
op per step. TensorBoard: ``train/avg_reward`` and ``train/optimal_action`` per step (the two
curves of the deck), and a picture of run 0's estimates per arm beside the true values.
The summary's eval returns are each run's mean reward over the last 10% of its steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from deeprl.algos.contract import TabularAlgorithm
from deeprl.config import BOOL, CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key

if TYPE_CHECKING:
    from omegaconf import DictConfig


@dataclass
class BanditConfig:
    selection: str = key("epsilon_greedy", CHOICE("greedy", "epsilon_greedy", "softmax", "ucb"), "how an arm is picked")
    epsilon: float = key(0.1, UNIT, "epsilon-greedy's exploration rate")
    step_size: float | None = key(None, Rule("float_or_null", 0.0, 1.0, low_open=True),
                                  "null: sample average 1/N(a); a number: constant step size")
    initial_value: float = key(0.0, FLOAT(), "Q_1(a); 5.0 = optimistic initial values")
    temperature: float = key(1.0, FLOAT(0.0, low_open=True), "softmax temperature")
    ucb_c: float = key(2.0, FLOAT(0.0), "UCB's exploration weight c")
    runs: int = key(2000, INT(1), "independent bandits")
    steps: int = key(1000, INT(1), "pulls per bandit")
    stationary: bool = key(True, BOOL, "false: q*(a) take random-walk steps (use a constant step size)")
    walk_std: float = key(0.01, FLOAT(0.0), "the random walk's step std")


class Bandit(TabularAlgorithm):
    name = "bandit"
    Config = BanditConfig

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return f"{cfg.algo.runs} runs x {cfg.algo.steps} pulls ({cfg.algo.runs * cfg.algo.steps} frames)"

    @classmethod
    def check(cls, cfg: DictConfig) -> None:
        if cfg.env.name != "bandit10":
            raise ConfigError(f"env: the bandit testbed runs on env=bandit10, got {cfg.env.name!r}")

    def checkpoint_components(self) -> dict:
        return {}

    def eval_policy(self):
        raise ConfigError("run_dir: a bandit run is a testbed over many bandits; its curves are the result")

    def learn(self, run, env, eval_env) -> dict:
        from deeprl.tabular.bandits import bandit_testbed
        from deeprl.tabular.report import arms_figure
        from deeprl.tabular.runs import Tables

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
