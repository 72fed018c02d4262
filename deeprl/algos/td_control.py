"""Model-free control from experience: Q-learning, SARSA, expected SARSA and approximate
(linear) Q-learning on a course MDP (*Module 4: Reinforcement Learning*, 4.4-4.5).

Reads top to bottom (its keys: ``deeprl/config/algos/td_control.py``): the table (or weights) and the behaviour policy, the learning loop
(``deeprl.tabular.control.td_control``, which steps all env copies at once and applies the
update rule of ``algo.name`` to every transition) with the deep agents' bookkeeping (``Session``:
logging, periodic greedy evaluation scored against value iteration, checkpoints, progress),
then the greedy policy's evaluation against the value-iteration optimum. TensorBoard:
``train/episode_return``, ``train/episode_length``, ``train/epsilon``, ``loss/td`` (mean |TD
error|), ``eval/episode_return``, ``eval/optimal_action_fraction`` and ``eval/return_gap``; the Q
table's greedy utilities and policy as a picture at every evaluation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import torch

from deeprl.algos.contract import TabularAlgorithm
from deeprl.run.evaluator import Evaluator, episode_stats
from deeprl.run.session import Session
from deeprl.tabular.control import Explorer, td_control
from deeprl.tabular.features import feature_table
from deeprl.tabular.runs import CourseScorer, Tables, drawing_q_values, finish, run_mdp, table_policy

if TYPE_CHECKING:
    from omegaconf import DictConfig


def make_explorer(algo: DictConfig):
    return Explorer(
        selection=algo.selection,
        epsilon_schedule=algo.epsilon_schedule,
        eps_start=algo.eps_start,
        eps_end=algo.eps_end,
        eps_anneal_frames=algo.eps_anneal_frames,
        glie_c=algo.glie_c,
        temperature=algo.temperature,
        optimistic_reward=algo.optimistic_reward,
        min_tries=algo.min_tries,
    )


class TDControl(TabularAlgorithm):
    """The four learners share everything but the update rule (``algo.name``)."""

    title: ClassVar[str]


    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = mdp = run_mdp(cfg)
        S, A = mdp.num_states, mdp.num_actions
        self.explorer = make_explorer(cfg.algo)
        self.features = None
        if self.name == "linear_q":
            self.features = feature_table(cfg.algo.features, mdp)
        # the learner's tables, checkpointed (resume continues them)
        self.tables = Tables(Q=torch.full((S, A), float(cfg.algo.initial_value), dtype=torch.float64),
                             N=torch.zeros(S, A, dtype=torch.float64),
                             w=torch.zeros(0 if self.features is None else self.features.shape[-1], dtype=torch.float64))

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def eval_policy(self):
        return table_policy(self.tables.Q)

    def learn(self, run, env, eval_env) -> dict:
        cfg, algo = self.cfg, self.cfg.algo
        state = run.register_and_restore({"frames": 0, "episodes": 0, "wall_seconds": 0.0}, tables=self.tables)
        scorer = CourseScorer(cfg, on_score=drawing_q_values(self.mdp, self.tables.Q, self.title))
        evaluator = Evaluator(cfg, run, eval_env, self.eval_policy(), state, scorer=scorer, video=False)
        session = Session.open(cfg, run, env, state, evaluator, frames_per_batch=env.batch_size[0])
        learner = {"Q": self.tables.Q, "N": self.tables.N, "frames": state["frames"], "episodes": state["episodes"]}
        if self.features is not None:
            learner["w"] = self.tables.w
        next_log = state["frames"] + algo.log_interval_frames
        returns_seen, lengths_seen, deltas = [], [], []

        def on_step(learner: dict, transition) -> bool:
            nonlocal next_log
            session.collected(transition)
            state["episodes"] = learner["episodes"]  # td_control counts them, at every step
            returns, lengths = episode_stats(transition)
            returns_seen.append(returns)
            lengths_seen.append(lengths)
            deltas.append(learner["last_delta"].abs().mean())
            frames = learner["frames"]
            if frames >= next_log or frames >= cfg.total_frames:
                next_log += algo.log_interval_frames
                episode = 1.0 + learner["episodes"] / env.batch_size[0]
                session.log_batch({
                    **session.count_episodes(torch.cat(returns_seen), torch.cat(lengths_seen)),
                    "train/epsilon": self.explorer.epsilon(frames, episode) if algo.selection == "epsilon_greedy" else None,
                    "loss/td": torch.stack(deltas).mean(),
                })
                returns_seen.clear(), lengths_seen.clear(), deltas.clear()
                state["episodes"] = learner["episodes"]
            return session.end_batch()

        td_control(env, self.name, cfg.total_frames, alpha=algo.alpha, alpha_schedule=algo.alpha_schedule,
                   alpha_power=algo.alpha_power, gamma=algo.gamma, explorer=self.explorer, features=self.features,
                   seed=cfg.seed, state=learner, on_step=on_step)
        session.close(None)
        Q = self.tables.Q
        title = f"{self.title}: max_a Q(s, a) after {state['frames']} frames"
        weights = {} if self.features is None else {"weights": [round(float(w), 6) for w in self.tables.w]}
        if weights and self.features.shape[-1] <= 16:  # a few weights are the lesson: what each feature is worth
            print(f"weights w ({cfg.algo.features} features): {', '.join(f'{w:.3f}' for w in weights['weights'])}")
        return finish(run, cfg, self.mdp, Q.max(-1).values, Q.argmax(-1), state["frames"], eval_env, title,
                      episodes=state["episodes"], **weights)


class QLearning(TDControl):
    title = "Q-learning"


class Sarsa(TDControl):
    title = "SARSA"


class ExpectedSarsa(TDControl):
    title = "expected SARSA"


class LinearQ(TDControl):
    """Approximate Q-learning with linear features (*Module 4: Reinforcement Learning*, 4.5): Q(s,a) = w . f(s,a),
    w <- w + alpha [r + gamma max_a' Q(s',a') - Q(s,a)] f(s,a)."""

    title = "linear Q-learning"

