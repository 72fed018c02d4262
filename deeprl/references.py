"""Reference scores per env, for ``python -m deeprl.compare --normalize random,optimal``: a run's
final return ``R`` becomes ``(R - random) / (optimal - random)``, 0 for random play and 1 for the
reference, so that envs on different scales share one axis.

* Course MDPs: both computed exactly from the run's own env keys. An evaluation episode's return is
  undiscounted and cut at ``env.max_episode_steps``, so ``optimal`` is the value iteration
  optimum of that return: V*(start) of the undiscounted MDP over a horizon of max_episode_steps
  (finite-horizon value iteration, :func:`horizon_value`); ``random`` is the same for the uniform
  random policy. (The discounted V*(start) the planners report is not on that scale: 0.30 on the
  gridworld, whose optimal episodes return 0.71.)
* CartPole: ``optimal`` is ``env.max_episode_steps`` (+1 per step); ``random`` measured.
* The pixel games and Pendulum: ``random`` is measured; ``optimal`` is a reference score measured
  by deeprl (Catch's is its maximum, 1), not an optimum: a normalised score above 1 beats it.

``python -m deeprl.references`` measures every ``random`` below (uniform random actions, each of
1,000 copies' first episode, seed 0) and prints them with the computed course references.
"""

from __future__ import annotations

from typing import Any

from deeprl.config.envs import COURSE_ENVS, ENV_KEYS, env_defaults
from deeprl.config.keys import key_defaults

RANDOM_EPISODES = 1000
# env -> (random play's mean return, the reference score, where the reference comes from), at the env's
# default keys (but num_envs and solved_return). Random play: `python -m deeprl.references`, 2026-12-15,
# 1,000 copies' first episodes, seed 0 (its standard error: CartPole 0.4, Pendulum 9, the pixel games
# 0.02-0.1). CartPole's reference is env.max_episode_steps, whatever the run's.
_TIME_LIMIT = "the time limit (+1 per step)"
_PPO = ("deeprl's PPO at its defaults (configs/tuned/ppo-<game>.yaml, 3M frames), seed 0, final evaluation, "
        "2026-12-15 (benchmarks/results/references-2026-12-15.md)")
_PENDULUM = ("deeprl's best Pendulum final evaluation: TD3 seed 2, -131.9 "
             "(benchmarks/results/bench-2026-12-15-pendulum.md)")
MEASURED: dict[str, tuple[float, float, str]] = {
    "cartpole": (22.311, 500.0, _TIME_LIMIT),
    "cartpole_gym": (22.157, 500.0, _TIME_LIMIT),
    "catch": (-0.814, 1.0, "the maximum: every ball caught"),
    "breakout": (0.371, 23.2, _PPO),
    "freeway": (0.371, 50.9, _PPO),
    "space_invaders": (4.039, 132.1, _PPO),
    "pendulum": (-1232.504, -131.9, _PENDULUM),
    "pendulum_gym": (-1236.665, -131.9, _PENDULUM + ", on env=pendulum: the same dynamics"),
}


def horizon_value(mdp, horizon: int, policy=None) -> float:
    """The expected undiscounted return from the start distribution of an episode of at most
    ``horizon`` steps, as the course envs sample it (deeprl/envs/tabular_env.py): under the best
    policy for that horizon (``policy`` None: finite-horizon value iteration) or under ``policy``
    (action probabilities ``[S, A]``)."""
    import torch

    U = torch.zeros(mdp.num_states, dtype=mdp.P.dtype)
    fixed = mdp.terminal_values()
    for _ in range(horizon):  # U_h from U_{h-1}: one undiscounted backup per step left
        Q = mdp.q_backup(U, 1.0)
        U = Q.max(-1).values if policy is None else torch.where(policy > 0, policy * Q, 0.0).sum(-1)  # -inf: not in A(s)
        U = torch.where(mdp.terminal, fixed, U)  # a terminal state's exit step (or none) ends the episode
    return float((mdp.start * U).sum())


def course_references(env_keys: dict[str, Any]) -> tuple[float, float]:
    """(random, optimal) for a course MDP built from ``env.*`` keys (name and the builder's keys)."""

    from deeprl.envs import make_mdp

    params = {k: v for k, v in env_keys.items() if k not in ("name", "num_envs", "solved_return", "max_episode_steps")}
    mdp = make_mdp(env_keys["name"], **params)
    horizon = int(env_keys["max_episode_steps"])
    return horizon_value(mdp, horizon, mdp.uniform_policy()), horizon_value(mdp, horizon)


def _differing_keys(env: str, env_keys: dict[str, Any]) -> list[str]:
    defaults = key_defaults(ENV_KEYS[env])
    skip = ("name", "num_envs", "solved_return", "max_episode_steps" if env.startswith("cartpole") else "")
    return [f"env.{k}={env_keys.get(k)!r} (the reference's {v!r})" for k, v in defaults.items()
            if k not in skip and env_keys.get(k) != v]


def reference_scores(env_keys: dict[str, Any]) -> dict[str, Any]:
    """``{"random", "optimal", "source"}`` for a run's ``env.*`` keys (without the ``env.`` prefix).
    Raises ValueError, saying why, for an env without references or keys they were not measured at."""
    env = env_keys["name"]
    if env in COURSE_ENVS:
        random, optimal = course_references(env_keys)
        return {"random": random, "optimal": optimal,
                "source": f"exact: the uniform policy and finite-horizon value iteration, {env_keys['max_episode_steps']} steps"}
    if env not in MEASURED:
        known = sorted({*COURSE_ENVS, *MEASURED})
        raise ValueError(f"no reference scores for env {env!r} (references exist for: {', '.join(known)})")
    differing = _differing_keys(env, env_keys)
    if differing:
        raise ValueError(f"the references of {env} were measured at its default keys; this run has {', '.join(differing)}")
    random, optimal, source = MEASURED[env]
    if env.startswith("cartpole"):  # the time limit: the run's, whatever the measured default
        optimal = float(env_keys["max_episode_steps"])
    return {"random": random, "optimal": optimal, "source": source}


def measure_random(env: str, episodes: int = RANDOM_EPISODES, seed: int = 0) -> float:
    """Random play's mean return on ``env`` at its default keys: uniform random actions, each copy's
    first episode (not the first ``episodes`` to end, which would favour short ones)."""
    import torch

    from deeprl.envs import make_env
    from deeprl.run.evaluator import evaluate_policy

    torch.manual_seed(seed)  # the random actions come from the action spec's sampler
    made = make_env(env, episodes, "cpu", seed=seed)
    max_steps = int(key_defaults(ENV_KEYS[env]).get("max_episode_steps", 100_000))
    return float(evaluate_policy(made, None, max_steps + 1).double().mean())


def main() -> None:
    print("| env | random (measured) | reference | source |\n|---|---|---|---|")
    for env in MEASURED:
        random, reference, source = MEASURED[env]
        print(f"| {env} | {measure_random(env):.4f} (shipped {random}) | {reference} | {source} |", flush=True)
    for env in COURSE_ENVS:
        random, optimal = course_references({"name": env, **env_defaults(env)})
        print(f"| {env} | {random:.4f} (exact) | {optimal:.4f} | finite-horizon value iteration |", flush=True)


if __name__ == "__main__":
    main()
