"""What a run on a course MDP shares: the envs it runs on, a table as a TorchRL policy,
checkpointable tables, the scorer of a greedy policy against value iteration's (given to the
evaluator of any agent on a course MDP), and the end of a tabular run (greedy evaluation,
distance to the optimum, the utility table printed as the grid, pictures, ``summary.json``).
"""

from __future__ import annotations

import torch
from omegaconf import DictConfig
from tensordict.nn import TensorDictModule

from deeprl.config import resolve_device
from deeprl.envs import env_kwargs, make_env, make_mdp
from deeprl.envs.mdp import TabularMDP
from deeprl.run.directory import Run
from deeprl.run.evaluator import evaluate_policy
from deeprl.seeding import seed_everything
from deeprl.tabular.planning import policy_gap


class Tables(torch.nn.Module):
    """Named tensors (Q, N, U, ...) as buffers, so torchrl.checkpoint saves and restores them."""

    def __init__(self, **tensors: torch.Tensor):
        super().__init__()
        for name, tensor in tensors.items():
            self.register_buffer(name, tensor.clone())


class _Lookup(torch.nn.Module):
    def __init__(self, table: torch.Tensor):
        super().__init__()
        self.table = table  # shared, not copied: the policy follows the learner's table

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        t = self.table
        return (t.argmax(-1) if t.ndim == 2 else t)[state.long()].long()


def table_policy(table: torch.Tensor) -> TensorDictModule:
    """Greedy policy ``state -> action`` from a Q table ``[S, A]`` or an action table ``[S]``."""
    return TensorDictModule(_Lookup(table), in_keys=["state"], out_keys=["action"])


def run_mdp(cfg: DictConfig) -> TabularMDP:
    """The MDP of the run's course env, built from the config's env parameters."""
    params = {k: v for k, v in env_kwargs(cfg.env).items() if k != "max_episode_steps"}
    return make_mdp(cfg.env.name, **params)


def course_envs(cfg: DictConfig, train_envs: int | None = None) -> tuple[object, object]:
    """Seed everything; the run's batched training env and the evaluation env (one copy per episode)."""
    seed_everything(cfg.seed)
    device = resolve_device(cfg.device)
    params = env_kwargs(cfg.env)
    env = make_env(cfg.env.name, train_envs or cfg.env.num_envs, device, seed=cfg.seed, **params)
    eval_env = make_env(cfg.env.name, cfg.eval.episodes, device, seed=cfg.seed + cfg.eval.seed_offset, **params)
    return env, eval_env


def greedy_eval(cfg: DictConfig, eval_env, table: torch.Tensor) -> torch.Tensor:
    return evaluate_policy(eval_env, table_policy(table), int(cfg.env.max_episode_steps))


def finish(
    run: Run,
    cfg: DictConfig,
    mdp: TabularMDP,
    U: torch.Tensor,
    policy: torch.Tensor,
    frames: int,
    eval_env,
    title: str,
    **extra,
) -> dict:
    """Evaluate the greedy ``policy``, compare it with the optimum, draw and print, summarise."""
    gamma = cfg.algo.gamma
    returns = greedy_eval(cfg, eval_env, policy)
    gap = policy_gap(mdp, policy, gamma)
    run.log(
        {
            "eval/episode_return": returns.mean(),
            "eval/optimal_action_fraction": gap["optimal_action_fraction"],
            "eval/return_gap": gap["return_gap"],
        },
        frames,
    )
    from deeprl.tabular.report import utility_table, value_figure  # matplotlib: loaded where a figure is drawn

    run.log_figure("values", value_figure(mdp, U, policy, title), frames)
    print(f"{title} ({mdp.name}, gamma={gamma}):\n{utility_table(mdp, U, policy)}")
    print(
        f"greedy policy: optimal in {100 * gap['optimal_action_fraction']:.0f}% of states; "
        f"return gap to value iteration {gap['return_gap'] if gap['return_gap'] is None else round(gap['return_gap'], 4)}"
    )
    solved = None if cfg.env.solved_return is not None else gap["optimal_action_fraction"] == 1.0
    return run.finish(
        frames,
        returns,
        solved=solved,
        utilities={str(s): float(u) for s, u in zip(mdp.states, U.tolist())},
        policy={str(s): mdp.actions[int(a)] for s, a, t in zip(mdp.states, policy.tolist(), mdp.terminal.tolist()) if not t},
        **gap,
        **extra,
    )


@torch.no_grad()
def policy_table(policy, mdp: TabularMDP, device: torch.device | str = "cpu") -> torch.Tensor:
    """The deterministic action a TorchRL policy (e.g. a deep agent's) takes in every state,
    by feeding it all one-hot observations at once."""
    from tensordict import TensorDict
    from torchrl.envs import ExplorationType, set_exploration_type

    S = mdp.num_states
    td = TensorDict(
        {"observation": torch.eye(S, device=device), "state": torch.arange(S, device=device)}, batch_size=[S]
    )
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        action = policy(td)["action"]
    return (action.argmax(-1) if action.ndim == 2 else action).long().cpu()


def optimality_report(run: Run, cfg: DictConfig, mdp: TabularMDP, policy, frames: int, device) -> dict:
    """Log and return how close a deep agent's greedy policy is to the value-iteration optimum."""
    actions = policy_table(policy, mdp, device)
    gap = policy_gap(mdp, actions, cfg.algo.gamma)
    run.log({"eval/optimal_action_fraction": gap["optimal_action_fraction"], "eval/return_gap": gap["return_gap"]}, frames)
    return {**gap, "policy": {str(s): mdp.actions[int(a)] for s, a, t in zip(mdp.states, actions.tolist(), mdp.terminal.tolist()) if not t}}


def drawing_q_values(mdp: TabularMDP, Q: torch.Tensor, title: str):
    """A :class:`CourseScorer`'s ``on_score`` for a learner of ``Q [S, A]`` (its table, updated in place):
    the greedy utilities max_a Q and their policy, drawn on a grid world at each evaluation."""

    def draw(run: Run, frames: int) -> None:
        from deeprl.tabular.report import is_grid, value_figure  # matplotlib: loaded where a figure is drawn

        if is_grid(mdp):
            run.log_figure("values", value_figure(mdp, Q.max(-1).values, Q.argmax(-1), title), frames)

    return draw


class CourseScorer:
    """Scores a deep agent's greedy policy on a course MDP against value iteration's (the
    evaluator's ``scorer``): logs and returns the optimal-action fraction and the return gap."""

    def __init__(self, cfg: DictConfig, on_score=None):
        self.cfg, self.mdp, self.on_score = cfg, run_mdp(cfg), on_score  # on_score(run, frames): a picture, say

    def __call__(self, run: Run, policy, frames: int, device) -> dict:
        report = optimality_report(run, self.cfg, self.mdp, policy, frames, device)
        if self.on_score is not None:
            self.on_score(run, frames)
        return report

    @torch.no_grad()
    def policy_view(self, run: Run, actor, frames: int, device) -> dict:
        """The course view of a policy-gradient agent: pi(a|s) in every state, drawn (``policy.png``
        and TensorBoard ``figures/policy``) and returned as {"action_probabilities": {state: {action: p}}}."""
        from tensordict import TensorDict

        from deeprl.tabular.report import policy_figure

        mdp, S = self.mdp, self.mdp.num_states
        obs = TensorDict({"observation": torch.eye(S, device=device)}, batch_size=[S])
        probs = actor.get_dist(obs).probs.cpu()
        run.log_figure("policy", policy_figure(mdp, probs, f"{run.cfg.algo.name}: pi(a|s)"), frames)
        return {"action_probabilities": {
            str(s): {a: round(float(p), 4) for a, p in zip(mdp.actions, row.tolist())}
            for s, row, t in zip(mdp.states, probs, mdp.terminal.tolist()) if not t
        }}


def course_scorer(cfg: DictConfig) -> CourseScorer | None:
    """On a course MDP, the scorer of a deep agent's greedy policy against value iteration's; None elsewhere."""
    from deeprl.envs.course import COURSE_MDPS

    return CourseScorer(cfg) if cfg.env.name in COURSE_MDPS else None
