"""Inverse RL: infer the reward an expert optimises, then plan on it (*Module 4: Reinforcement
Learning*, 4.7: "once you know the reward, you can do better than the expert").

``maxent_irl`` is Ziebart et al.'s (2008) maximum-entropy IRL on a course MDP. The reward is one
number per state, R_theta(s) = theta_s (one-hot state features). The expert is modelled as choosing
actions with probability proportional to exp of their soft value, which is the soft Bellman backup:

    Q(s, a) = R_theta(s) + gamma sum_s' P(s' | s, a) V(s'),   V(s) = log sum_a exp Q(s, a),
    pi_theta(a | s) = exp(Q(s, a) - V(s))                     (V = R_theta at a terminal state)

Under pi_theta, D_theta(s) = sum_t gamma^t D_t(s) is the expected discounted number of visits to s
in an episode of at most T steps (``env.max_episode_steps``): D_0 = the start distribution, and
D_{t+1}(s') = sum_{s, a} D_t(s) pi_theta(a | s) P(s' | s, a) over the states that are not terminal. A
terminal state is counted once, when it is entered. (Discounted as the soft backup is: with gamma = 1
this is Ziebart's count.) The demonstrations' log-likelihood rises along

    grad_theta = f~ - D_theta,    f~(s) = sum_t gamma^t [s_t = s], averaged over the demonstrated episodes,

which is the gap between the expert's feature counts and the model's: the reward is raised where the
expert goes more often than the model predicts. Adam climbs it for ``algo.iterations`` steps.

Then value iteration on R_theta gives the policy the run ends with. The expert (``algo.expert``:
``optimal``, value iteration's policy, or a finished run's greedy policy) records
``algo.expert_episodes`` episodes, with a uniformly random action at each step with probability
``algo.expert_noise``: a suboptimal expert. Scored by the true reward, the plan on R_theta can do
better than that expert. TensorBoard, per iteration: ``irl/visitation_gap`` (|f~ - D_theta|, summed
over states), ``irl/demo_log_likelihood`` (the mean log pi_theta(a | s) of the demonstrated steps),
and ``irl/plan_return`` (the exact expected return, by the true reward, of the plan on R_theta), beside
``irl/expert_return``, the noisy expert's.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictModule

from deeprl.algos.contract import TabularAlgorithm
from deeprl.algos.experts import DEMONSTRATIONS, expert_policy, load_demonstrations, record, save_demonstrations
from deeprl.algos.imitation import Mixture
from deeprl.algos.passive import UniformRandom
from deeprl.envs import env_kwargs, make_env
from deeprl.envs.mdp import tabular_mdp
from deeprl.tabular import value_iteration
from deeprl.tabular.planning import start_value
from deeprl.tabular.runs import Tables, finish, policy_table, run_mdp, table_policy

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig

    from deeprl.config.files import Trust


# ---- the math, in plain torch: the lesson ----------------------------------------------------------

def soft_policy(mdp, reward: torch.Tensor, gamma: float, tol: float = 1e-10, max_sweeps: int = 10_000) -> torch.Tensor:
    """pi_theta(a | s) ``[S, A]`` of the soft Bellman backup on the state reward ``reward [S]``."""
    P, terminal, allowed = mdp.P, mdp.terminal, mdp.available
    V = torch.where(terminal, reward, torch.zeros_like(reward))
    for _ in range(max_sweeps):
        Q = (reward[:, None] + gamma * P @ V).masked_fill(~allowed, -torch.inf)  # [S, A]
        new = torch.where(terminal, reward, torch.logsumexp(Q, -1))
        done = (new - V).abs().max() < tol
        V = new
        if done:
            break
    return torch.exp(Q - V[:, None]).masked_fill(~allowed, 0.0)


def expected_visits(mdp, policy: torch.Tensor, horizon: int, gamma: float) -> torch.Tensor:
    """D(s) ``[S]``: the expected discounted visits sum_t gamma^t P(s_t = s) to each state in an
    episode of at most ``horizon`` steps under ``policy [S, A]`` from the start distribution; a
    terminal state is counted when entered."""
    live = (~mdp.terminal).to(policy.dtype)
    P_pi = torch.einsum("sa,sat->st", policy, mdp.P)  # P(s' | s) under the policy
    D, total = mdp.start.to(policy.dtype), torch.zeros(mdp.num_states, dtype=policy.dtype)
    for t in range(horizon):
        total = total + gamma**t * D
        D = (D * live) @ P_pi  # the episode ends at a terminal state: nothing moves on from it
    return total


def demonstrated_visits(states: torch.Tensor, next_states: torch.Tensor, episodes: torch.Tensor, terminal: torch.Tensor,
                        num_states: int, gamma: float) -> torch.Tensor:
    """f~(s) ``[S]``: the discounted visits per demonstrated episode, counted as :func:`expected_visits`
    counts them: gamma^t for the state of step t, and for the terminal state an episode enters last
    (where the episode's last step does not already start from it, as an exit step does)."""
    first = torch.ones_like(episodes, dtype=torch.bool)
    first[1:] = episodes[1:] != episodes[:-1]
    start_row = torch.cummax(torch.where(first, torch.arange(len(episodes)), 0), 0).values
    t = torch.arange(len(episodes)) - start_row  # each row's step within its episode
    last = torch.ones_like(first)
    last[:-1] = first[1:]
    entered = last & terminal[next_states] & (next_states != states)
    counts = torch.zeros(num_states, dtype=torch.float64).index_add_(0, states, gamma ** t.double())
    counts.index_add_(0, next_states[entered], gamma ** (t[entered] + 1).double())
    return counts / int(first.sum())


# ---- the algorithm ---------------------------------------------------------------------------------


class MaxEntIRL(TabularAlgorithm):
    title = "maximum-entropy IRL"

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        return f"{cfg.algo.expert_episodes} demonstrated episodes, {cfg.algo.iterations} iterations"

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        self.mdp = run_mdp(cfg)
        self.expert = None  # read_inputs
        self.tables = Tables(theta=torch.zeros(self.mdp.num_states, dtype=torch.float64))

    def read_inputs(self, env, trust: Trust) -> None:
        self.expert = expert_policy(self.cfg, env, self.cfg.algo.expert, trust)

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def plan(self):
        """Value iteration on R_theta: (U, greedy policy)."""
        m = self.mdp
        learned = tabular_mdp(m.states, m.actions, m.P, self.tables.theta, m.terminal, m.start, "state",
                              name=f"{m.name} (R_theta)", allowed=m.allowed)
        return value_iteration(learned, self.cfg.algo.gamma)

    def eval_policy(self):
        return table_policy(self.plan()[1])

    def true_return(self, policy: torch.Tensor) -> float | None:
        """The exact expected undiscounted return, by the true reward, of ``policy`` (actions [S] or
        probabilities [S, A]); None where it is unbounded (a policy that may never end)."""
        return start_value(self.mdp, policy, 1.0)

    def demonstrations(self, run, env):
        """The noisy expert's episodes (recorded and saved in the run directory; a resumed run reads
        them back), and its policy [S, A]."""
        cfg, algo, mdp = self.cfg, self.cfg.algo, self.mdp
        generator = torch.Generator().manual_seed(cfg.seed)
        uniform = mdp.uniform_policy()
        randomly = TensorDictModule(UniformRandom(uniform, generator), in_keys=["state"], out_keys=["action"])
        noisy = Mixture(randomly, self.expert, algo.expert_noise, generator)  # the random action with prob. noise
        if run.resuming and (run.dir / DEMONSTRATIONS).is_dir():
            demonstrations = load_demonstrations(run.dir / DEMONSTRATIONS, env, key="resume",
                                                 load_unverified=run.trust.unverified)
        else:
            recorder = make_env(cfg.env.name, algo.expert_episodes, "cpu", seed=cfg.seed + 1, **env_kwargs(cfg.env))
            demonstrations = record(recorder, noisy, int(cfg.env.max_episode_steps))
            save_demonstrations(demonstrations, run.dir / DEMONSTRATIONS)
        greedy = torch.nn.functional.one_hot(policy_table(self.expert, mdp), mdp.num_actions).double()
        return demonstrations, (1 - algo.expert_noise) * greedy + algo.expert_noise * uniform

    def learn(self, run, env, eval_env) -> dict:
        cfg, algo, mdp = self.cfg, self.cfg.algo, self.mdp
        state = run.register_and_restore({"frames": 0, "iterations": 0}, tables=self.tables)  # resume: theta, the count
        run.open_logger(state["iterations"])
        demonstrations, expert = self.demonstrations(run, env)
        state["frames"] = int(demonstrations.shape[0])
        states, actions = demonstrations["state"].long(), demonstrations["action"].long()
        f = demonstrated_visits(states, demonstrations["next", "state"].long(), demonstrations["episode"], mdp.terminal,
                                mdp.num_states, algo.gamma)
        theta = self.tables.theta
        optimizer = torch.optim.Adam([theta.requires_grad_()], lr=algo.lr)
        expert_return = self.true_return(expert)
        horizon = int(cfg.env.max_episode_steps)
        for i in range(state["iterations"] + 1, algo.iterations + 1):  # (a resumed run's Adam starts afresh)
            with torch.no_grad():
                pi = soft_policy(mdp, theta, algo.gamma)
                gap = f - expected_visits(mdp, pi, horizon, algo.gamma)
            theta.grad = -gap  # ascend the log-likelihood: Adam minimises
            optimizer.step()
            scalars = {"irl/visitation_gap": gap.abs().sum(),
                       "irl/demo_log_likelihood": torch.log(pi[states, actions].clamp_min(1e-300)).mean(),
                       "irl/expert_return": expert_return}
            if i % algo.log_interval == 0 or i == algo.iterations:
                scalars["irl/plan_return"] = self.true_return(self.plan()[1])
            run.log(scalars, i)
            state["iterations"] = i
        theta.requires_grad_(False)
        run.save_checkpoint(state, force=True)
        U, policy = self.plan()
        plan_return = self.true_return(policy)
        print(f"expected return by the true reward: the expert's (noise {algo.expert_noise}) {expert_return:.4f}, "
              f"the plan on R_theta's {plan_return:.4f}")
        return finish(run, cfg, mdp, U, policy, state["frames"], eval_env,
                      f"{self.title}: the plan on the learned reward R_theta", expert_return=expert_return,
                      plan_return=plan_return, learned_reward={str(s): round(float(r), 6) for s, r in zip(mdp.states, theta)},
                      demonstrated_steps=int(demonstrations.shape[0]))
