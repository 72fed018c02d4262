"""Action masking: an env that gives an action mask (in its Dict observation, or in info) has its invalid
actions never taken, in training and in evaluation; the masked policy-gradient terms and the masked
bootstrap max, by hand on small cases."""

import json

import gymnasium as gym
import pytest
import torch
import user_envs
from conftest import run_cli
from tensordict import TensorDict

import deeprl
from deeprl.config import ConfigError
from deeprl.envs import make_env
from deeprl.train import resolve_config

BUDGET = ["total_frames=3000", "logger=none", "env.max_episode_steps=20", "eval.episodes=4", "eval.interval_frames=1000",
          "checkpoint.interval_frames=1000"]
MASKERS = ["dqn", "rainbow", "pqn", "ppo", "a2c", "reinforce"]


@pytest.mark.parametrize("mask_in", ["observation", "info"])
@pytest.mark.parametrize("algo", MASKERS)
def test_a_masked_action_is_never_taken_in_training_or_evaluation(tmp_path, algo, mask_in):
    """MaskedCorridor's jump is worth +2 and never valid: none is taken, random warm-up and
    epsilon-greedy steps included, and the greedy evaluation walks (at best 1 - 3 x 0.1)."""
    user_envs.MaskedCorridor.invalid = 0
    summary = deeprl.learn(algo, env=user_envs.MaskedCorridor, overrides=[*BUDGET, f"env.kwargs.mask_in={mask_in}"],
                           run_dir=tmp_path / "run")
    assert user_envs.MaskedCorridor.invalid == 0
    assert summary["eval_return_mean"] <= 0.7 + 1e-6
    agent = deeprl.load(tmp_path / "run", trust_run_code=True)
    env = gym.wrappers.TimeLimit(user_envs.MaskedCorridor(mask_in=mask_in), 20)  # a young policy may walk back and forth
    mean, _ = deeprl.evaluate_policy(agent, env, episodes=3, seed=0)
    assert user_envs.MaskedCorridor.invalid == 0 and mean <= 0.7 + 1e-6


@pytest.mark.parametrize("algo", ["dqn", "ppo"])
def test_without_the_mask_the_same_learner_takes_the_invalid_jump(tmp_path, algo):
    """The test above can fail: with no mask given, the jump's +2 is learnt, and taken."""
    user_envs.MaskedCorridor.invalid = 0
    summary = deeprl.learn(algo, env=user_envs.MaskedCorridor, overrides=[*BUDGET, "env.kwargs.mask_in=none"],
                           run_dir=tmp_path / "run")
    assert user_envs.MaskedCorridor.invalid > 100 and summary["eval_return_mean"] == pytest.approx(2.0)


def test_a_masked_env_trains_from_the_command_line(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=ppo", "env=gym", "env.make=user_envs:MaskedCorridor", *BUDGET,
                   f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((run_dir / "summary.json").read_text())["eval_return_mean"] <= 0.7 + 1e-6  # no jump


def test_an_algorithm_that_does_not_mask_is_refused_on_a_masked_env_in_one_line(tmp_path):
    with pytest.raises(ConfigError) as err:
        deeprl.learn("recurrent_ppo", env=user_envs.MaskedCorridor, overrides=BUDGET, run_dir=tmp_path / "run")
    assert str(err.value) == ("env: gym (user_envs:MaskedCorridor) masks its actions (action_mask), and recurrent_ppo "
                              "would take masked ones: use a2c, dqn, gail, ppo, pqn, rainbow, reinforce, rlhf")
    assert not (tmp_path / "run").exists()


def test_a_dict_observation_is_its_parts_flattened_a_discrete_one_one_hot_and_the_mask_apart():
    env = make_env("gym", 2, seed=0, make="user_envs:MaskedCorridor", kwargs={"length": 4}, max_episode_steps=10)
    start = env.reset()
    # sorted by name, as Gymnasium's Dict keeps them: length (Discrete(10), one-hot), then position
    expected = torch.zeros(2, 11)
    expected[:, 4] = 1.0
    assert torch.equal(start["observation"], expected)
    assert torch.equal(start["action_mask"], torch.tensor([[False, True, False]] * 2))  # no left at the start
    step = env.step(start.set("action", torch.tensor([[0, 1, 0]] * 2)))["next"]
    assert torch.allclose(step["observation"][:, 10], torch.full((2,), 0.25))
    assert torch.equal(step["action_mask"], torch.tensor([[True, True, False]] * 2))


def test_the_masked_policy_gradient_terms_are_the_valid_actions_own_by_hand():
    """log pi(a|s) and the entropy of the masked categorical are those of the softmax over the valid
    actions' logits alone, and an invalid action's logit gets no gradient."""
    from deeprl.nets.actor_critic import make_actor_critic

    cfg = resolve_config(["algo=ppo", "env=gym", "env.make=user_envs:MaskedCorridor", "env.max_episode_steps=10"])
    env = make_env("gym", 1, seed=0, make="user_envs:MaskedCorridor", max_episode_steps=10)
    actor, _ = make_actor_critic(cfg, env)
    logits = torch.tensor([[1.0, 2.0, 3.0], [0.5, -1.0, 2.0]], requires_grad=True)
    mask = torch.tensor([[True, False, True], [False, True, True]])
    dist = actor.build_dist_from_params(TensorDict(logits=logits, action_mask=mask, batch_size=[2]))
    actions = torch.tensor([[0, 0, 1], [0, 1, 0]])  # one-hot, as the env's OneHot spec: 2, then 1
    valid = [logits[0, [0, 2]], logits[1, [1, 2]]]
    by_hand_log_prob = torch.stack([valid[0][1] - valid[0].logsumexp(0), valid[1][0] - valid[1].logsumexp(0)])
    by_hand_entropy = torch.stack([-(v.softmax(0) * v.log_softmax(0)).sum() for v in valid])
    assert torch.allclose(dist.log_prob(actions), by_hand_log_prob)
    assert torch.allclose(dist.entropy(), by_hand_entropy)
    (dist.log_prob(actions).sum() + dist.entropy().sum()).backward()
    assert logits.grad[0, 1] == 0 and logits.grad[1, 0] == 0  # the invalid actions' logits


def test_dqns_bootstrap_max_is_over_the_next_states_valid_actions_by_hand():
    from deeprl.algos.dqn import DQN

    for double in ("true", "false"):
        cfg = resolve_config(["algo=dqn", "env=gym", "env.make=user_envs:MaskedCorridor", "env.max_episode_steps=10",
                              f"algo.double_dqn={double}", "algo.gamma=0.5"])
        env = make_env("gym", 1, seed=0, make="user_envs:MaskedCorridor", max_episode_steps=10)
        dqn = DQN(cfg, env)
        q_values = torch.tensor([[5.0, 1.0, 3.0]])
        dqn.target_network = dqn.q_network = lambda obs: q_values.expand(obs.shape[0], 3)
        after = TensorDict(observation=torch.zeros(2, 11), reward=torch.ones(2, 1), terminated=torch.tensor([[False], [True]]),
                           action_mask=torch.tensor([[False, True, True], [False, True, True]]), batch_size=[2])
        target = dqn.td_target(TensorDict(next=after, batch_size=[2]))
        assert torch.allclose(target, torch.tensor([1 + 0.5 * 3.0, 1.0]))  # 3, not the invalid 5; none past a termination
