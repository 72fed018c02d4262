"""Model-free control from experience: Q-learning, SARSA, expected SARSA and approximate
(linear) Q-learning on a course MDP (course deck 4.4-4.5).

Reads top to bottom: envs, the table (or weights) and the behaviour policy, the learning loop
(``deeprl.tabular.control.td_control``, which steps all env copies at once and applies the
update rule of ``algo.name`` to every transition), then the greedy policy's evaluation against
the value-iteration optimum. TensorBoard: ``train/episode_return``, ``train/episode_length``,
``train/epsilon``, ``loss/td`` (mean |TD error|), ``eval/episode_return``,
``eval/optimal_action_fraction`` and ``eval/return_gap``; the Q table's greedy utilities and
policy as a picture at every evaluation.
"""

from __future__ import annotations

import time

import torch
from omegaconf import DictConfig

from deeprl.algos.tabular_common import (
    Tables,
    course_envs,
    finish,
    greedy_eval,
    table_policy,
)
from deeprl.run import Progress, Run, episode_stats, seed_everything
from deeprl.tabular.control import Explorer, grid_features, one_hot_features, td_control
from deeprl.tabular.planning import policy_gap
from deeprl.tabular.report import is_grid, value_figure

TITLES = {"qlearning": "Q-learning", "sarsa": "SARSA", "expected_sarsa": "expected SARSA", "linear_q": "linear Q-learning"}


def make_explorer(algo: DictConfig) -> Explorer:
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


def train(cfg: DictConfig, run: Run, network=None) -> dict:
    algo = cfg.algo
    seed_everything(cfg.seed)
    mdp, env, eval_env = course_envs(cfg)
    S, A = mdp.num_states, mdp.num_actions
    explorer = make_explorer(algo)
    features = None
    if algo.name == "linear_q":
        features = grid_features(mdp.states, A) if algo.features == "grid" else one_hot_features(S, A)

    # ---- the learner's tables, checkpointed (resume continues them) ------------------------
    tables = Tables(Q=torch.zeros(S, A, dtype=torch.float64), N=torch.zeros(S, A, dtype=torch.float64),
                    w=torch.zeros(0 if features is None else features.shape[-1], dtype=torch.float64))
    state = run.checkpointing({"frames": 0, "episodes": 0, "wall_seconds": 0.0}, tables=tables)
    if run.resuming:
        env.set_seed(cfg.seed + state["frames"])
    run.open_writer(state["frames"])
    learner = {"Q": tables.Q, "N": tables.N, "frames": state["frames"], "episodes": state["episodes"]}
    if features is not None:
        learner["w"] = tables.w

    progress = Progress(cfg.progress, cfg.total_frames, initial=state["frames"], log=run.log_file)
    next_log = state["frames"] + algo.log_interval_frames
    next_eval = (state["frames"] // cfg.eval.interval_frames + 1) * cfg.eval.interval_frames
    returns_seen, lengths_seen, deltas = [], [], []
    started, start_frames = time.monotonic(), state["frames"]

    def on_step(learner: dict, transition) -> bool:
        nonlocal next_log, next_eval
        frames = learner["frames"]
        returns, lengths = episode_stats(transition)
        returns_seen.append(returns)
        lengths_seen.append(lengths)
        deltas.append(learner["last_delta"].abs().mean())
        if frames >= next_log or frames >= cfg.total_frames:
            next_log += algo.log_interval_frames
            ret, length = torch.cat(returns_seen), torch.cat(lengths_seen)
            episode = 1.0 + learner["episodes"] / env.batch_size[0]
            eps = explorer.epsilon(frames, episode) if algo.selection == "epsilon_greedy" else None
            fps = (frames - start_frames) / max(time.monotonic() - started, 1e-9)
            run.log({
                "train/episode_return": ret.float().mean() if ret.numel() else None,
                "train/episode_length": length.float().mean() if length.numel() else None,
                "train/epsilon": eps,
                "train/fps": fps,
                "loss/td": torch.stack(deltas).mean(),
            }, frames)
            progress.update(frames, ret=ret.float().mean().item() if ret.numel() else None, fps=fps)
            returns_seen.clear(), lengths_seen.clear(), deltas.clear()
        if frames >= next_eval:
            next_eval += cfg.eval.interval_frames
            policy = learner["Q"].argmax(-1)
            gap = policy_gap(mdp, policy, algo.gamma)
            run.log({
                "eval/episode_return": greedy_eval(cfg, eval_env, learner["Q"]).mean(),
                "eval/optimal_action_fraction": gap["optimal_action_fraction"],
                "eval/return_gap": gap["return_gap"],
            }, frames)
            if is_grid(mdp):
                run.log_figure("values", value_figure(mdp, learner["Q"].max(-1).values, policy, TITLES[algo.name]), frames)
        state["frames"], state["episodes"] = frames, learner["episodes"]
        run.save_checkpoint(state)
        return False

    # ---- learning loop ----------------------------------------------------------------------
    td_control(
        env,
        algo.name,
        cfg.total_frames,
        alpha=algo.alpha,
        alpha_schedule=algo.alpha_schedule,
        alpha_power=algo.alpha_power,
        gamma=algo.gamma,
        explorer=explorer,
        features=features,
        seed=cfg.seed,
        state=learner,
        on_step=on_step,
    )
    progress.close()
    run.save_checkpoint(state, force=True)

    # ---- the greedy policy of the learned Q ------------------------------------------------
    Q = learner["Q"]
    title = f"{TITLES[algo.name]}: max_a Q(s, a) after {state['frames']} frames"
    return finish(run, cfg, mdp, Q.max(-1).values, Q.argmax(-1), state["frames"], eval_env, title,
                  episodes=state["episodes"])


def make_eval_policy(cfg: DictConfig, env, network=None):
    mdp = env.base_env.mdp
    tables = Tables(Q=torch.zeros(mdp.num_states, mdp.num_actions, dtype=torch.float64),
                    N=torch.zeros(mdp.num_states, mdp.num_actions, dtype=torch.float64), w=torch.zeros(0))
    return table_policy(tables.Q), {"tables": tables}
