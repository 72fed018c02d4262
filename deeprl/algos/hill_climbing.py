"""Hill climbing: Kohl & Stone's (2004) gait learning, as Bryan Pardo's *Reinforcement Learning* writes
it ("An Example: Learning to Walk"; *Module 4*, 4.6). Policy search: a policy is scored by its mean
return over whole episodes (``deeprl/algos/policy_search.py``).

The policy has parameters theta. Each iteration scores ``algo.tests`` perturbed settings theta + delta,
each delta_i drawn from {-eps, 0, +eps}, each setting over ``algo.episodes`` episodes. Then, for every
theta_i, it averages the scores of the settings with delta_i = +eps, 0 and -eps, and moves theta_i
towards the largest: by +step, 0 or -step (``algo.update=sign``). ``algo.update=normalized`` is the
paper's own rule: the adjustment A_i = avg+ - avg- (0 where avg0 is largest), scaled to length
``step`` over all parameters.

The policies (``algo.policy``):

* ``linear``: a = argmax_a theta_a . [o, 1], deterministic (a linear policy on CartPole);
* ``softmax``: pi(a | o) proportional to exp(theta_a . o), sampled while searching, greedy in
  evaluation. On a course MDP's one-hot o this is the softmax table pi(a | s) ~ exp theta[s, a].

Every setting's episodes run as copies of one batched env, all settings at once: an iteration is one
rollout. TensorBoard, per iteration: ``search/score_mean`` and ``search/score_best`` (the settings'
scores), ``search/step_norm`` (how far theta moved) and, on a course MDP, ``search/expected_return``
(theta's policy's exact expected return, which the scores estimate). The greedy policy's ``eval/*``
are on the frames axis, as for every algorithm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from tensordict.nn import TensorDictModule
from torchrl.modules import ProbabilisticActor

from deeprl.algos.contract import OwnLoopAlgorithm
from deeprl.algos.policy_search import scores
from deeprl.config.envs import env_family
from deeprl.nets.actor_critic import categorical, greedy_policy
from deeprl.run.evaluator import Evaluator
from deeprl.run.session import Progress
from deeprl.tabular.planning import start_value
from deeprl.tabular.runs import Tables, course_scorer, run_mdp

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig


# ---- the update, in plain torch: the lesson --------------------------------------------------------

def perturbations(num_params: int, tests: int, epsilon: float, generator: torch.Generator) -> torch.Tensor:
    """``[tests, num_params]``: each delta_i drawn uniformly from {-epsilon, 0, +epsilon}."""
    return (torch.randint(3, (tests, num_params), generator=generator) - 1).double() * epsilon


def sign_averages(deltas: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
    """``[3, num_params]``: for every theta_i, the mean score of the settings whose delta_i was 0, +eps
    and -eps (rows in that order); -inf where no setting had that sign."""
    rows = []
    for sign in (0.0, 1.0, -1.0):
        chosen = (torch.sign(deltas) == sign).double()  # [tests, params]
        count = chosen.sum(0)
        mean = (chosen * scores[:, None]).sum(0) / count.clamp_min(1)
        rows.append(torch.where(count > 0, mean, torch.full_like(mean, -torch.inf)))
    return torch.stack(rows)


def hill_climbing_step(deltas: torch.Tensor, scores: torch.Tensor, step: float, update: str = "sign") -> torch.Tensor:
    """The change of theta from one iteration's perturbations ``deltas [tests, params]`` and their
    ``scores [tests]``.

    ``sign`` (the deck): theta_i moves by +step if avg+ is the largest of its three averages, by
    -step if avg- is, not at all if avg0 is (ties keep theta_i: 0 comes first).
    ``normalized`` (Kohl & Stone): A_i = avg+ - avg-, 0 where avg0 is the largest, and theta moves by
    step * A / |A|."""
    averages = sign_averages(deltas, scores)
    largest = averages.argmax(0)  # 0: avg0, 1: avg+, 2: avg-; the first of equals
    if update == "sign":
        return step * torch.tensor([0.0, 1.0, -1.0], dtype=deltas.dtype)[largest]
    # an empty sign's average is -inf; one with no setting on either side cannot say which way to go
    plus, minus = averages[1], averages[2]
    A = torch.where((largest == 0) | ~torch.isfinite(plus) | ~torch.isfinite(minus), torch.zeros_like(plus), plus - minus)
    norm = A.norm()
    return A * (step / norm) if norm > 0 else A


# ---- the policies ----------------------------------------------------------------------------------

class LinearLogits:
    """logits_a = theta_a . [o, 1] (``bias``) or theta_a . o, for ``settings`` parameter settings at
    once: copy b of the env runs setting b // ``copies`` (one setting, all copies, in evaluation)."""

    def __init__(self, obs_dim: int, num_actions: int, bias: bool, device):
        self.obs_dim, self.num_actions, self.bias = obs_dim, num_actions, bias
        self.theta = torch.zeros(1, obs_dim + bias, num_actions, dtype=torch.float32, device=device)
        self.copies = 1

    @property
    def num_params(self) -> int:
        return (self.obs_dim + self.bias) * self.num_actions

    def set(self, flat: torch.Tensor, copies: int = 1) -> None:
        """Run the settings ``flat [settings, num_params]``, each on ``copies`` consecutive env copies."""
        self.theta = flat.reshape(-1, self.obs_dim + self.bias, self.num_actions).to(self.theta)
        self.copies = copies

    def __call__(self, observation: torch.Tensor) -> torch.Tensor:
        o = observation.flatten(1).to(self.theta.dtype)
        if self.bias:
            o = torch.cat([o, torch.ones_like(o[:, :1])], -1)
        theta = self.theta if self.theta.shape[0] == 1 else self.theta.repeat_interleave(self.copies, 0)
        return torch.einsum("bd,bda->ba", o, theta.expand(o.shape[0], -1, -1))


def make_policies(logits: LinearLogits, action_spec, policy: str):
    """(the policy the search runs, the greedy policy evaluation runs), TorchRL modules over
    ``observation``: a ProbabilisticActor over the logits (a categorical over the env's actions,
    indices or one-hot), and its most probable action."""
    actor = ProbabilisticActor(TensorDictModule(logits, in_keys=["observation"], out_keys=["logits"]),
                               in_keys=["logits"], distribution_class=categorical("auto", action_spec), spec=action_spec)
    greedy = greedy_policy(actor, action_spec)
    return (actor if policy == "softmax" else greedy), greedy


# ---- the search ----------------------------------------------------------------------------------


class HillClimbing(OwnLoopAlgorithm):

    @classmethod
    def budget(cls, cfg: DictConfig) -> str:
        a = cfg.algo
        return f"{a.iterations} iterations x {a.tests} settings x {a.episodes} episodes"

    @classmethod
    def make_train_env(cls, cfg: DictConfig, num_envs: int | None = None, seed: int | None = None):
        """One copy per (setting, episode): an iteration's settings all run in one rollout."""
        return super().make_train_env(cfg, num_envs or cfg.algo.tests * cfg.algo.episodes, seed)

    def __init__(self, cfg: DictConfig, env, network=None):
        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        obs_dim = int(torch.Size(env.observation_spec["observation"].shape[1:]).numel())
        course = env_family(cfg.env.name) == "course"
        self.mdp = run_mdp(cfg) if course else None
        self.policy = cfg.algo.policy if cfg.algo.policy != "auto" else ("softmax" if course else "linear")
        # the softmax table has no bias: on one-hot observations theta[s, a] is the whole policy
        self.logits = LinearLogits(obs_dim, spec.space.n, bias=self.policy == "linear", device=env.device)
        self.search_policy, self.greedy = make_policies(self.logits, spec, self.policy)
        theta = cfg.algo.init_std * torch.randn(self.logits.num_params, generator=torch.Generator().manual_seed(cfg.seed),
                                                dtype=torch.float64)
        self.tables = Tables(theta=theta)

    def checkpoint_components(self) -> dict:
        return {"tables": self.tables}

    def eval_policy(self):
        self.logits.set(self.tables.theta[None])
        return self.greedy

    def expected_return(self) -> float | None:
        """On a course MDP, the exact expected return of the search's policy at theta from the start
        distribution (discounted by ``algo.gamma``), what the sampled scores estimate; None elsewhere
        and where it is unbounded (gamma = 1 and a policy that may never end)."""
        if self.mdp is None:
            return None
        self.logits.set(self.tables.theta[None])
        logits = self.logits(torch.eye(self.mdp.num_states, device=self.logits.theta.device)).double().cpu()
        probs = torch.softmax(logits, -1) if self.policy == "softmax" else torch.nn.functional.one_hot(
            logits.argmax(-1), self.mdp.num_actions).double()
        return start_value(self.mdp, probs, self.cfg.algo.gamma)

    def learn(self, run, env, eval_env) -> dict:
        cfg, algo = self.cfg, self.cfg.algo
        state = run.register_and_restore({"frames": 0, "updates": 0, "episodes": 0, "wall_seconds": 0.0},
                                         tables=self.tables)
        theta = self.tables.theta
        run.open_logger(state["frames"])
        evaluator = Evaluator(cfg, run, eval_env, self.eval_policy(), state, scorer=course_scorer(cfg), video=False)
        progress = Progress(cfg.progress, algo.iterations, initial=state["updates"], log=run.log_file, unit="iteration")
        max_steps = int(cfg.env.max_episode_steps)
        step = algo.epsilon if algo.step is None else algo.step
        stopped = False
        while state["updates"] < algo.iterations and not stopped:
            # a generator per iteration: a resumed run draws what the uninterrupted one would
            generator = torch.Generator().manual_seed(cfg.seed * 1_000_003 + state["updates"])
            deltas = perturbations(theta.numel(), algo.tests, algo.epsilon, generator)
            self.logits.set(theta + deltas, copies=algo.episodes)
            score, frames = scores(env, self.search_policy, algo.tests, algo.episodes, max_steps)
            change = hill_climbing_step(deltas, score, step, algo.update)
            theta += change
            state["updates"] += 1
            state["frames"] += frames
            state["episodes"] += algo.tests * algo.episodes
            run.log({"search/score_mean": score.mean(), "search/score_best": score.max(), "search/step_norm": change.norm(),
                     "search/expected_return": self.expected_return()}, state["updates"])
            self.eval_policy()
            stopped = evaluator.maybe_evaluate(state["frames"])
            run.save_checkpoint(state)
            progress.update(state["updates"], score=score.mean().item(), eval=evaluator.last)
        progress.close()
        run.save_checkpoint(state, force=True)
        self.eval_policy()
        return evaluator.finish(state["frames"], stopped_on_solve=stopped, iterations=state["updates"],
                                expected_return=self.expected_return(), theta=[round(float(t), 6) for t in theta])
