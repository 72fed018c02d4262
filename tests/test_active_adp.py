"""Active ADP (*Module 4*, 4.3-4.4): the plan on a learned model, its exploration function, and a
run that reaches value iteration's policy from experience alone."""

import pytest
import torch
from conftest import read_summary, run_cli, scalars

from deeprl.algos.active_adp import plan
from deeprl.envs import make_mdp
from deeprl.tabular import value_iteration
from deeprl.tabular.passive import ModelEstimate


def _model_from(mdp, visits: float = 100.0) -> ModelEstimate:
    """A model whose counts are ``visits`` times P exactly (transition rewards), as if learned without
    noise: a move into a terminal state ends the episode, so the sampled env counts it into END."""
    S, terminal = mdp.num_states, mdp.terminal
    P = torch.where(terminal[:, None, None], 0.0, mdp.P)  # nothing moves out of a terminal state
    on = torch.where(terminal[None, None, :], 0.0, P)  # the moves that go on
    model = ModelEstimate(S, mdp.num_actions)
    model.counts[..., :S], model.counts[..., S] = visits * on, visits * P[..., terminal].sum(-1)
    model.reward_sums[..., :S] = visits * on * mdp.R
    model.reward_sums[..., S] = visits * (P * mdp.R)[..., terminal].sum(-1)
    return model


def test_the_plan_on_an_exact_model_is_value_iteration_s():
    mdp = make_mdp("five_state")
    U, policy = value_iteration(mdp, 0.9, tol=1e-12)
    Q, sweeps = plan(_model_from(mdp), mdp.available, 0.9, tol=1e-12)
    live = ~mdp.terminal
    assert torch.allclose(Q[live], mdp.q_backup(U, 0.9)[live], atol=1e-9) and sweeps > 1
    assert torch.equal(Q.argmax(-1)[live], policy[live])


def test_the_exploration_function_values_an_action_tried_fewer_than_n_e_times_at_r_plus():
    """f(u, n) = R+ if n < N_e else u: the chain's A-left tried 3 times (< 5) is worth R+ = 50 to the
    optimistic plan, which therefore goes left; the plain plan goes right, to the +10."""
    mdp = make_mdp("chain")
    model = _model_from(mdp)
    A, left = mdp.state_index("A"), mdp.action_index("left")
    model.counts[A, left] *= 3 / 100
    optimistic, _ = plan(model, mdp.available, 0.9, optimistic=50.0, min_tries=5)
    plain, _ = plan(model, mdp.available, 0.9)
    assert optimistic[A, left] == 50.0 and optimistic[A].argmax() == left
    assert plain[A, left] == pytest.approx(0.9 * 9.0) and plain[A].argmax() == mdp.action_index("right")
    # an untried action leads nowhere in the plain plan: R^ = 0 and END is worth 0
    model.counts[A, left] = 0.0
    plain, _ = plan(model, mdp.available, 0.9)
    assert plain[A, left] == 0.0
    # an action outside A(s) is worth -inf to both
    recycling = make_mdp("recycling")
    Q, _ = plan(_model_from(recycling), recycling.available, 0.9, optimistic=100.0, min_tries=1_000)
    assert Q[recycling.state_index("high"), recycling.action_index("recharge")] == -torch.inf


@pytest.mark.slow
def test_active_adp_from_the_cli_reaches_the_planners_policy_on_the_gridworld_and_resumes(tmp_path):
    run_dir = tmp_path / "adp"
    proc = run_cli("deeprl.train", "algo=active_adp", "env=gridworld", "total_frames=40000", "checkpoint.interval_frames=10000",
                   "algo.log_interval_frames=64",
                   f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    first = read_summary(run_dir)
    assert first["optimal_action_fraction"] == 1.0 and first["return_gap"] == 0.0 and first["solved"]
    tags = scalars(run_dir)
    for tag in ("train/episode_return", "train/untried_fraction", "plan/start_value", "eval/optimal_action_fraction"):
        assert tag in tags, tag
    assert tags["train/untried_fraction"][0][1] > tags["train/untried_fraction"][-1][1] == 0.0  # every action tried N_e times
    assert first["optimistic_value"] == pytest.approx(1.0 / (1 - 0.9))  # the +1 exit, as if paid every step
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=60000")
    assert proc.returncode == 0, proc.stderr
    second = read_summary(run_dir)
    assert second["frames"] > first["frames"] and second["optimal_action_fraction"] == 1.0
    # the resumed run kept its model: no action is untried at its first point
    after = [v for frames, v in scalars(run_dir)["train/untried_fraction"] if frames > first["frames"]]
    assert after and after[0] == 0.0
