"""The tuned Atari configs are rl-zoo's ``atari`` hyperparameters (DLR-RM/rl-baselines3-zoo,
hyperparams/dqn.yml, ppo.yml, a2c.yml) in deeprl's units. Composed without ale-py (nothing is built)."""

import pytest

from deeprl.train import resolve_config


def _atari(algo: str):
    return resolve_config([f"algo={algo}", "env=atari", "env.id=ALE/Breakout-v5"])


def test_dqn_on_atari_is_rl_zoos():
    cfg = _atari("dqn")
    a = cfg.algo
    assert cfg.total_frames == 10_000_000 and (a.buffer_size, a.lr, a.batch_size, a.warmup_frames) == (100_000, 1e-4, 32, 100_000)
    assert a.frames_per_batch / a.updates_per_batch == 4  # train_freq 4, gradient_steps 1
    assert a.frames_per_batch % cfg.env.num_envs == 0
    # target_update_interval 1000 env steps, counted here in gradient steps
    assert (a.target_update, a.target_update_interval * a.frames_per_batch / a.updates_per_batch) == ("hard", 1000)
    assert (a.eps_start, a.eps_end, a.eps_anneal_frames) == (1.0, 0.01, 1_000_000)  # exploration_fraction 0.1 of 1e7
    assert (a.double_dqn, a.loss, a.max_grad_norm, a.gamma) == (False, "smooth_l1", 10.0, 0.99)  # SB3's DQN


@pytest.mark.parametrize("algo, copies, steps", [("ppo", 8, 128), ("a2c", 16, 5)])
def test_the_policy_gradients_on_atari_are_rl_zoos(algo, copies, steps):
    cfg = _atari(algo)
    a = cfg.algo
    assert (cfg.env.num_envs, a.frames_per_batch // cfg.env.num_envs, cfg.total_frames) == (copies, steps, 10_000_000)
    assert (a.entropy_coef, a.max_grad_norm, a.init, a.shared_torso) == (0.01, 0.5, "orthogonal", True)
    if algo == "ppo":  # lin_2.5e-4, lin_0.1, 4 epochs of 256, vf_coef 0.5
        assert (a.lr, a.anneal, a.clip_epsilon, a.anneal_clip, a.epochs, a.minibatch_size, a.value_coef) == (
            2.5e-4, True, 0.1, True, 4, 256, 0.5)
    else:  # SB3's A2C: lr 7e-4 constant, gae_lambda 1, no advantage normalisation; vf_coef 0.25
        assert (a.lr, a.anneal, a.gae_lambda, a.normalize_advantage, a.value_coef) == (7e-4, False, 1.0, False, 0.25)


@pytest.mark.parametrize("algo", ["dqn", "ppo", "a2c"])
def test_atari_evaluations_act_epsilon_greedily_and_games_start_with_fire(algo):
    cfg = _atari(algo)
    assert cfg.eval.epsilon == 0.05 and cfg.env.fire_reset is True  # Mnih et al. 2015; SB3's FireResetEnv
    assert resolve_config([f"algo={algo}"]).eval.epsilon == 0.0  # elsewhere evaluations are greedy
