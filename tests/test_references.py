"""deeprl.references: the scores ``deeprl.compare --normalize random,optimal`` rescales by, checked by
hand on small MDPs, against sampled episodes, and against a fresh measurement of the shipped values."""

import pytest
import torch

from deeprl.config import env_defaults
from deeprl.envs import make_env
from deeprl.envs.mdp import tabular_mdp
from deeprl.references import MEASURED, course_references, horizon_value, measure_random, reference_scores
from deeprl.run.evaluator import evaluate_policy


def _corridor(convention: str):
    """s0 -fwd-> s1 -fwd-> goal; stay stays. Transition rewards: +1 per fwd. State rewards: see below."""
    P = torch.zeros(3, 2, 3, dtype=torch.float64)
    P[0, 0, 1] = P[1, 0, 2] = 1.0  # fwd
    P[0, 1, 0] = P[1, 1, 1] = 1.0  # stay
    P[2, :, 2] = 1.0
    if convention == "transition":
        R = torch.zeros(3, 2, 3, dtype=torch.float64)
        R[0, 0, 1] = R[1, 0, 2] = 1.0
    else:
        R = torch.tensor([-1.0, -1.0, 10.0], dtype=torch.float64)  # R(s) of the state left; the goal's exit pays 10
    return tabular_mdp(["s0", "s1", "goal"], ["fwd", "stay"], P, R, terminal=[False, False, True],
                       reward_convention=convention)


UNIFORM = torch.full((3, 2), 0.5, dtype=torch.float64)


def test_horizon_values_by_hand_transition_rewards():
    mdp = _corridor("transition")
    assert [horizon_value(mdp, h) for h in (1, 2, 5)] == [1.0, 2.0, 2.0]  # the best return within h steps
    # uniform: V1(s1) = V1(s0) = 0.5; V2(s0) = 0.5 (1 + V1(s1)) + 0.5 (0 + V1(s0)) = 1.0
    assert horizon_value(mdp, 1, UNIFORM) == pytest.approx(0.5)
    assert horizon_value(mdp, 2, UNIFORM) == pytest.approx(1.0)


def test_horizon_values_by_hand_state_rewards_with_the_exit_step():
    mdp = _corridor("state")
    # -1 leaving s0, -1 leaving s1, then the goal's exit step pays 10: 3 steps for the best return
    assert [horizon_value(mdp, h) for h in (1, 2, 3, 9)] == [-1.0, -2.0, 8.0, 8.0]
    # uniform, from the back: V1 = (-1, -1, 10); V2(s1) = -1 + 0.5 (10 - 1) = 3.5, V2(s0) = -1 + 0.5 (-1 - 1) = -2
    assert horizon_value(mdp, 2, UNIFORM) == pytest.approx(-2.0)
    assert horizon_value(mdp, 3, UNIFORM) == pytest.approx(-1 + 0.5 * 3.5 + 0.5 * -2.0)


@pytest.mark.slow
@pytest.mark.parametrize("env", ["gridworld", "cliffwalking"])
def test_the_exact_random_reference_is_what_random_episodes_return(env):
    keys = {"name": env, **env_defaults(env)}
    random, optimal = course_references(keys)
    torch.manual_seed(1)
    returns = evaluate_policy(make_env(env, 20_000, seed=1), None, keys["max_episode_steps"] + 1).double()
    assert abs(returns.mean().item() - random) < 4 * returns.std().item() / len(returns) ** 0.5
    assert optimal > random


def test_the_optimal_reference_is_at_least_what_value_iteration_s_policy_earns():
    from deeprl.envs import make_mdp
    from deeprl.tabular.planning import value_iteration

    keys = {"name": "gridworld", **env_defaults("gridworld")}
    mdp = make_mdp("gridworld", **{k: v for k, v in keys.items() if k not in ("name", "max_episode_steps")})
    _, policy = value_iteration(mdp, 0.99)
    greedy = torch.nn.functional.one_hot(policy.long(), mdp.num_actions).double()
    _, optimal = course_references(keys)
    assert optimal >= horizon_value(mdp, keys["max_episode_steps"], greedy) - 1e-9
    assert optimal == pytest.approx(horizon_value(mdp, keys["max_episode_steps"], greedy), abs=1e-3)


def test_the_shipped_random_cartpole_score_matches_a_fresh_measurement():
    fresh = measure_random("cartpole", episodes=2000, seed=1)  # each copy's first episode
    assert abs(fresh - MEASURED["cartpole"][0]) < 1.0  # ~2.5 standard errors of the two measurements


def test_references_follow_the_run_s_keys_and_refuse_what_they_do_not_cover():
    assert reference_scores({"name": "cartpole", **env_defaults("cartpole"), "max_episode_steps": 200})["optimal"] == 200
    with pytest.raises(ValueError, match="no reference scores for env 'mujoco'"):
        reference_scores({"name": "mujoco", "id": "HalfCheetah-v5"})
    with pytest.raises(ValueError, match=r"measured at its default keys; this run has env.sticky=0.3 \(the reference's 0.1\)"):
        reference_scores({"name": "breakout", **env_defaults("breakout"), "sticky": 0.3})
    slippery = reference_scores({"name": "frozenlake", **env_defaults("frozenlake")})
    assert 0 < slippery["random"] < slippery["optimal"] <= 1  # computed from the keys, not a table
