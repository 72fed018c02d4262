"""deeprl.load: a run's trained policy back in the user's code. ``agent.act`` takes raw observations, one
or a batch, NumPy or torch, and gives the actions deeprl.evaluate's greedy policy takes;
``deeprl.evaluate_policy`` scores it on a Gymnasium env of the user's."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import TINY, copy_run, tiny_with
from torchrl.envs.utils import ExplorationType, set_exploration_type

import deeprl
from deeprl.config import ConfigError
from deeprl.envs.normalisation import observation_normalizer
from deeprl.evaluate import run_on_its_env

ON_POLICY = ["total_frames=512", "algo.frames_per_batch=128", "algo.minibatch_size=64", "algo.epochs=1", "eval.episodes=2",
             "eval.interval_frames=256", "checkpoint.interval_frames=256", "logger=none", "env.num_envs=4"]
OFF_POLICY = tiny_with("logger=none", "eval.video=false")


def test_a_loaded_agent_acts_on_one_observation_or_a_batch_in_numpy_or_torch(checkpointed_dqn):
    agent = deeprl.load(checkpointed_dqn)
    batch = np.random.default_rng(0).normal(size=(5, 4)).astype(np.float32)
    actions = agent.act(batch)
    assert isinstance(actions, np.ndarray) and actions.shape == (5,) and set(actions.tolist()) <= {0, 1}
    assert [int(agent.act(row)) for row in batch] == actions.tolist()  # one at a time: the same
    from_torch = agent.act(torch.from_numpy(batch))
    assert isinstance(from_torch, torch.Tensor) and from_torch.tolist() == actions.tolist()
    assert isinstance(agent.act(batch[0]).item(), int)  # a Discrete action, as Gymnasium's env.step takes it
    with pytest.raises(ValueError, match=r"observation: expected shape \(4,\) \(or a batch of them\), got \(3,\)"):
        agent.act(np.zeros(3, np.float32))


def test_evaluate_policy_returns_the_mean_and_std_over_gymnasium_episodes(checkpointed_dqn):
    agent = deeprl.load(checkpointed_dqn)
    env = gym.make("CartPole-v1")
    mean, std = deeprl.evaluate_policy(agent, env, episodes=4, seed=7)
    returns = []
    for episode in range(4):  # the same loop by hand
        observation, _ = env.reset(seed=7 + episode)
        total, done = 0.0, False
        while not done:
            observation, reward, terminated, truncated, _ = env.step(int(agent.act(observation)))
            total, done = total + reward, terminated or truncated
        returns.append(total)
    assert (mean, std) == (pytest.approx(np.mean(returns)), pytest.approx(np.std(returns)))
    with pytest.raises(ValueError, match="episodes: expected an integer >= 1, got 0"):
        deeprl.evaluate_policy(agent, env, episodes=0)


def test_loading_is_under_evaluates_trust_rules(checkpointed_dqn, tmp_path):
    run_dir = copy_run(checkpointed_dqn, tmp_path)
    config = run_dir / "config.yaml"
    config.write_text(config.read_text().replace("_target_: deeprl.nets.MLP", "_target_: os.system"))
    with pytest.raises(ConfigError, match="network._target_: .* names code that deeprl does not ship"):
        deeprl.load(run_dir)


def _greedy_rollout(run_dir, copies: int = 50, steps: int = 20):
    """deeprl.evaluate's env and greedy policy on ``copies`` copies for ``steps`` steps: the observations
    it saw (raw: before the run's normaliser), where each episode began, the actions it took, and a
    recurrent actor's hidden state after each step."""
    cfg, env, policy = run_on_its_env(run_dir, copies, None, None, False, False)
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        rollout = env.rollout(steps, policy, break_when_any_done=False)
    observations = rollout["observation"]
    normalizer = observation_normalizer(env)
    if normalizer is not None:
        observations = normalizer.denorm(rollout.select("observation"))["observation"]
    actions = rollout["action"]
    if actions.dtype == torch.int64 and actions.ndim == 3:  # one-hot: the index, as Gymnasium's Discrete
        actions = actions.argmax(-1)
    return observations, rollout.get("is_init", None), actions, rollout.get(("next", "actor_h"), None)


RUNS = {
    "dqn": ["dqn", "cartpole", OFF_POLICY],
    "ppo-discrete": ["ppo", "cartpole", ON_POLICY],
    "ppo-continuous": ["ppo", "pendulum", ON_POLICY],
    "recurrent_ppo": ["recurrent_ppo", "cartpole", ON_POLICY],
    "sac": ["sac", "pendulum", tiny_with("logger=none", "eval.video=false", "total_frames=1200", "algo.warmup_frames=1000",
                                         base=[o for o in TINY if not o.startswith("algo.eps_anneal")])],
    "dqn-cnn": ["dqn", "catch", OFF_POLICY],
    "ppo-gym-normalised": ["ppo", "Acrobot-v1", [*ON_POLICY, "env.normalize_observations=true"]],
    "sac-normalised": ["sac", "mujoco", tiny_with("logger=none", "eval.video=false", "total_frames=1200", "algo.warmup_frames=1000",
                                                  "env.normalize_observations=true", "env.id=InvertedPendulum-v5",
                                                  base=[o for o in TINY if not o.startswith("algo.eps_anneal")])],
}


@pytest.mark.slow
@pytest.mark.parametrize("run", list(RUNS))
def test_a_loaded_agent_takes_the_actions_of_deeprl_evaluates_greedy_policy(tmp_path, run):
    """On 1,000 observations (50 copies, 20 steps) of the run's own evaluation env; a recurrent policy
    carries its state step by step, reset where an episode began."""
    if run == "sac-normalised":
        pytest.importorskip("mujoco")
    algo, env, overrides = RUNS[run]
    deeprl.learn(algo, env=env, overrides=overrides, run_dir=tmp_path / "run")
    observations, starts, actions, hidden = _greedy_rollout(tmp_path / "run")
    agent = deeprl.load(tmp_path / "run")
    assert observations.shape[:2] == (50, 20)
    assert (agent.normalizer is not None) == run.endswith("normalised")
    if agent.recurrent:
        state, taken = None, []
        for t in range(observations.shape[1]):
            action, state = agent.act(observations[:, t], state, episode_start=starts[:, t])
            taken.append(action)
            assert torch.allclose(state["actor_h"], hidden[:, t], atol=1e-5)  # reset where an episode began
        assert starts[:, 1:].any()  # some episodes began within the rollout
        taken = torch.stack(taken, 1)
    else:
        taken = agent.act(observations.flatten(0, 1)).reshape(actions.shape)
    if actions.is_floating_point():
        assert torch.allclose(taken, actions, atol=1e-5)
    else:
        assert torch.equal(taken, actions)
