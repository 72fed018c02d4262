"""Policy enumeration: "if there are a small number of policies, we can exhaustively try them all"
(Bryan Pardo's *Reinforcement Learning*, "Learning Policies Directly"; *Module 4*, 4.6). Policy
search: a policy is scored by its mean return over whole episodes (``deeprl/algos/policy_search.py``).

Every deterministic policy of a course MDP is run for ``algo.episodes`` episodes, and the best mean
return wins. Two policies that act alike in every state either of them reaches are one policy (the
deck counts three on ``env=three_policies``: they score 3, 12 and -988). Every policy's episodes run
as copies of one batched env, in one rollout. TensorBoard, per policy: ``search/score``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictModule

from deeprl.algos.contract import TabularAlgorithm
from deeprl.algos.policy_search import scores
from deeprl.config import ConfigError
from deeprl.tabular.planning import policy_evaluation
from deeprl.tabular.runs import Tables, course_envs, finish, run_mdp, table_policy

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig


# ---- the distinct policies of an MDP, and the search over them ------------------------------------

def distinct_policies(mdp, limit: int) -> list[dict[int, int]]:
    """Every deterministic policy of ``mdp`` as {state: action} over the states it reaches from the
    start distribution; two policies that agree wherever either goes are one. States whose actions
    all do the same (same P and R rows) are not choices. More than ``limit`` raises ValueError."""
    S, A = mdp.num_states, mdp.num_actions
    R = mdp.R if mdp.reward_convention == "transition" else mdp.R[:, None, None].expand(S, A, S)
    actions = [mdp.available[s].nonzero().squeeze(-1).tolist() for s in range(S)]  # A(s)
    choice = [not bool(mdp.terminal[s]) and any(
        not (torch.equal(mdp.P[s, a], mdp.P[s, actions[s][0]]) and torch.equal(R[s, a], R[s, actions[s][0]]))
        for a in actions[s]) for s in range(S)]
    found: list[dict[int, int]] = []

    def grow(policy: dict[int, int]) -> None:
        # the states this partial policy reaches; the first unassigned choice among them branches
        seen, frontier = set(), [s for s in range(S) if mdp.start[s] > 0]
        while frontier:
            s = frontier.pop()
            if s in seen:
                continue
            seen.add(s)
            if choice[s] and s not in policy:
                for a in actions[s]:
                    grow({**policy, s: a})
                return
            if not mdp.terminal[s]:
                frontier += (mdp.P[s, policy.get(s, actions[s][0])] > 0).nonzero().squeeze(-1).tolist()
        if len(found) >= limit:
            raise ValueError(f"more than {limit}")
        found.append(dict(sorted(policy.items())))

    grow({})
    return found


class PolicyEnumeration(TabularAlgorithm):

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return f"every policy x {cfg.algo.episodes} episodes"

    @classmethod
    def make_envs(cls, cfg: DictConfig):
        """One env copy per (policy, episode): every policy runs in one rollout."""
        return course_envs(cfg, train_envs=len(cls.enumerate(cfg, run_mdp(cfg))) * cfg.algo.episodes)

    @staticmethod
    def enumerate(cfg: DictConfig, mdp) -> list[dict[int, int]]:
        try:
            return distinct_policies(mdp, cfg.algo.max_policies)
        except ValueError:
            raise ConfigError(f"algo.max_policies: {cfg.env.name} has more than {cfg.algo.max_policies} distinct "
                              f"policies, each of which would run; expected an MDP with at most that many (raise "
                              f"algo.max_policies, or search: algo=hill_climbing)") from None

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = run_mdp(cfg)
        self.policies = self.enumerate(cfg, self.mdp)
        self.tables = Tables(policy=torch.zeros(self.mdp.num_states, dtype=torch.long),
                             scores=torch.zeros(len(self.policies), dtype=torch.float64))

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def eval_policy(self):
        return table_policy(self.tables.policy)

    def table(self, policy: dict[int, int]) -> torch.Tensor:
        """The policy as an action per state (the state's first action where it has no choice or never goes)."""
        actions = self.mdp.available.int().argmax(-1)
        for s, a in policy.items():
            actions[s] = a
        return actions

    def path(self, actions: torch.Tensor) -> str | None:
        """The states the policy visits, "0 -> 1 -> 4 -> 5", where the start and every step are certain."""
        mdp = self.mdp
        s, visited = int(mdp.start.argmax()), []
        if mdp.start[s] < 1:
            return None
        while not mdp.terminal[s]:
            if s in visited:  # it goes round for ever
                return " -> ".join([*(str(mdp.states[v]) for v in visited), str(mdp.states[s]), "..."])
            visited.append(s)
            if mdp.P[s, actions[s]].max() < 1:
                return None
            s = int(mdp.P[s, actions[s]].argmax())
        return " -> ".join(str(mdp.states[v]) for v in [*visited, s])

    def learn(self, run, env, eval_env) -> dict:
        cfg, mdp, episodes = self.cfg, self.mdp, self.cfg.algo.episodes
        run.open_logger(0)
        tables = torch.stack([self.table(p) for p in self.policies])  # [policies, S]
        # copy b of the env runs policy b // episodes
        runner = TensorDictModule(lambda state: tables.to(state.device).repeat_interleave(episodes, 0)
                                  [torch.arange(state.shape[0], device=state.device), state], in_keys=["state"],
                                  out_keys=["action"])
        score, frames = scores(env, runner, len(self.policies), episodes, int(cfg.env.max_episode_steps))
        rows = []
        for i, (policy, actions) in enumerate(zip(self.policies, tables)):
            run.log({"search/score": score[i]}, i + 1)
            rows.append({"actions": {str(mdp.states[s]): mdp.actions[a] for s, a in policy.items()},
                         "path": self.path(actions), "score": round(float(score[i]), 6)})
        best = int(score.argmax())  # the first of equals
        run.log({"search/best_score": score[best]}, len(self.policies))
        width = max(len(row["path"] or str(row["actions"])) for row in rows)
        print(f"{len(rows)} policies, each run for {episodes} episodes:")
        for i, row in enumerate(rows):
            mark = "  <- best" if i == best else ""
            print(f"  policy {i + 1}: {row['path'] or row['actions']!s:<{width}}  mean return {row['score']:.2f}{mark}")
        self.tables.policy.copy_(tables[best])
        self.tables.scores.copy_(score)
        state = run.register_and_restore({"frames": frames, "policies": len(rows)}, tables=self.tables)
        run.save_checkpoint(state, force=True)
        try:
            U = policy_evaluation(mdp, tables[best], cfg.algo.gamma)
        except torch.linalg.LinAlgError:  # gamma = 1 and the best policy never ends: no finite utilities
            U = torch.full((mdp.num_states,), float("nan"), dtype=torch.float64)
        title = f"policy enumeration: U of the best of {len(rows)} policies"
        return finish(run, cfg, mdp, U, tables[best], frames, eval_env, title, policies=rows, best_policy=best + 1)
