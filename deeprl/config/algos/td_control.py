"""The keys of ``deeprl/algos/td_control.py``, and the rules between them."""

from __future__ import annotations

from dataclasses import dataclass

from deeprl.config.algos import algorithm
from deeprl.config.keys import CHOICE, FLOAT, INT, UNIT, ConfigError, Rule, key


@algorithm("qlearning", "deeprl.algos.td_control:QLearning", "tabular")
@algorithm("sarsa", "deeprl.algos.td_control:Sarsa", "tabular")
@algorithm("expected_sarsa", "deeprl.algos.td_control:ExpectedSarsa", "tabular")
@dataclass
class TDControlConfig:
    gamma: float = key(0.9, UNIT, "discount")
    alpha: float = key(1.0, FLOAT(0.0, 1.0, low_open=True), "step size; with alpha_schedule=visits: alpha / N(s,a)^alpha_power")
    alpha_schedule: str = key("visits", CHOICE("constant", "visits"), "constant | visits")
    alpha_power: float = key(0.7, FLOAT(0.5, 1.0, low_open=True), "in (0.5, 1]: Robbins-Monro")
    initial_value: float = key(0.0, FLOAT(), "Q_0(s, a); > 0 is optimistic")
    selection: str = key("epsilon_greedy", CHOICE("epsilon_greedy", "softmax", "exploration_function", "greedy"),
                         "how the behaviour policy picks actions")
    epsilon_schedule: str = key("glie", CHOICE("constant", "linear", "glie"),
                                "constant (eps_start) | linear (eps_start -> eps_end) | glie (glie_c / k, episode k)")
    eps_start: float = key(0.1, UNIT, "epsilon at the start")
    eps_end: float = key(0.01, UNIT, "epsilon at the end (linear)")
    eps_anneal_frames: int = key(100_000, INT(1), "frames of the linear schedule")
    glie_c: float = key(1.0, FLOAT(0.0, low_open=True), "GLIE's c")
    temperature: float = key(1.0, FLOAT(0.0, low_open=True), "softmax temperature")
    optimistic_reward: float = key(1.0, FLOAT(), "exploration function: R+ ...")
    min_tries: int = key(5, INT(0), "... for actions tried fewer than N_e times")
    log_interval_frames: int = key(5000, INT(1), "frames between TensorBoard points")

    @classmethod
    def check(cls, cfg) -> None:
        if cfg.algo.eps_end > cfg.algo.eps_start:
            raise ConfigError(f"algo.eps_end: expected <= algo.eps_start ({cfg.algo.eps_start}), got {cfg.algo.eps_end}")


@algorithm("linear_q", "deeprl.algos.td_control:LinearQ", "tabular")
@dataclass
class LinearQConfig(TDControlConfig):
    alpha: float = key(0.1, FLOAT(0.0, 1.0, low_open=True), "step size of the weights")
    alpha_schedule: str = key("constant", CHOICE("constant", "visits"), "constant | visits")
    features: str = key("grid", Rule("str"), "grid: per action (1, x, y) (grid envs only) | onehot: one per (s, a) | "
                                             "pacman: the decks' Pac-Man features | a name given to register_features")

    @classmethod
    def check(cls, cfg) -> None:
        super().check(cfg)
        grids = ("gridworld", "frozenlake", "cliffwalking")
        if cfg.algo.features == "grid" and cfg.env.name not in grids:
            raise ConfigError(f"algo.features: 'grid' needs a grid env ({', '.join(grids)}), got env={cfg.env.name}; use onehot")
