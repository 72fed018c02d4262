"""make_env: batched TorchRL envs with terminated and truncated kept apart."""

import numpy as np
import pytest
import torch
from conftest import needs
from torchrl.envs.utils import check_env_specs

from deeprl.envs import make_env
from deeprl.run.evaluator import episode_stats, evaluate_policy, evaluation_policy


@pytest.mark.parametrize("num_envs", [1, 3])
def test_cartpole_is_batched_and_passes_spec_checks(num_envs):
    env = make_env("cartpole", num_envs=num_envs, seed=0)
    assert env.batch_size == torch.Size([num_envs])
    check_env_specs(env)
    assert {"terminated", "truncated", "done"} <= set(env.full_done_spec.keys())


def test_truncation_is_not_termination():
    env = make_env("cartpole", num_envs=4, seed=0, max_episode_steps=5)
    rollout = env.rollout(12, break_when_any_done=False)
    truncated = rollout["next", "truncated"].squeeze(-1)
    terminated = rollout["next", "terminated"].squeeze(-1)
    # random CartPole episodes last > 5 steps almost surely: the time limit truncates them
    assert truncated[:, 4].all() and not terminated[:, 4].any()
    assert (rollout["next", "done"] == (rollout["next", "terminated"] | rollout["next", "truncated"])).all()
    # truncated transitions carry the true final observation, and the next step starts afresh
    assert (rollout["step_count"][:, 5] == 0).all()
    assert not torch.equal(rollout["next", "observation"][:, 4], rollout["observation"][:, 5])


def test_same_seed_same_episodes_and_different_seed_differs():
    a = make_env("cartpole", num_envs=2, seed=7).rollout(30, break_when_any_done=False)
    b = make_env("cartpole", num_envs=2, seed=7).rollout(30, break_when_any_done=False)
    c = make_env("cartpole", num_envs=2, seed=8).rollout(30, break_when_any_done=False)
    assert torch.equal(a["observation"][:, 0], b["observation"][:, 0])
    assert not torch.equal(a["observation"][:, 0], c["observation"][:, 0])


@pytest.mark.parametrize("env_name", ["cartpole", "breakout"])  # one-hot and index actions
def test_an_evaluation_epsilon_replaces_that_share_of_the_greedy_actions_with_random_ones(env_name):
    from tensordict.nn import TensorDictModule

    env = make_env(env_name, num_envs=2000, seed=0)
    zero = env.action_spec.zero()
    if zero.ndim > 1:  # one-hot: action 0
        zero[..., 0] = 1
    greedy = TensorDictModule(lambda obs: zero, in_keys=["observation"], out_keys=["action"])  # always action 0
    td = env.reset()
    assert evaluation_policy(greedy, env, 0.0) is greedy
    torch.manual_seed(0)
    actions = evaluation_policy(greedy, env, 0.3)(td.clone())["action"]
    assert env.action_spec.is_in(actions)
    index = actions.argmax(-1) if actions.ndim > 1 else actions
    n = env.action_spec.space.n
    # replaced with probability 0.3, by an action uniform over n, action 0 among them
    assert abs((index != 0).float().mean().item() - 0.3 * (n - 1) / n) < 0.03, (index != 0).float().mean()
    assert torch.equal(greedy(td.clone())["action"], zero)  # the greedy policy itself is unchanged


def test_evaluate_policy_returns_each_copys_first_episode():
    def alternate(td):  # deterministic: push left on even steps, right on odd ones
        right = (td["step_count"] % 2).long().squeeze(-1)
        td["action"] = torch.nn.functional.one_hot(right, 2)
        return td

    env = make_env("cartpole", num_envs=5, seed=3)
    returns = evaluate_policy(env, alternate, max_steps=500)
    env.set_seed(3)
    rollout = env.rollout(500, alternate, break_when_any_done=False)
    first = []
    for i in range(5):
        done = rollout["next", "done"][i].squeeze(-1)
        t = int(done.nonzero()[0])
        first.append(float(rollout["next", "episode_reward"][i, t]))
    assert returns.tolist() == first
    # and the episode bookkeeping agrees with the rewards
    ret, length = episode_stats(rollout)
    assert torch.equal(ret, length.float())  # CartPole pays 1 per step


def test_unknown_env_and_bad_num_envs():
    with pytest.raises(ValueError, match="unknown env 'nope'; known envs: asterix, atari, bandit10, breakout, cartpole, cartpole_gym, catch, chain, "
                       "cliffwalking, five_state, freeway, frozenlake, goal_grid, gridworld, gym, memory, mujoco, pacman, pendulum, "
                       "pendulum_gym, recycling, seaquest, space_invaders"):
        make_env("nope")
    with pytest.raises(ValueError, match="num_envs: expected an integer >= 1, got 0"):
        make_env("cartpole", num_envs=0)


@pytest.mark.slow
def test_torch_cartpole_matches_gymnasium_step_for_step():
    """Same initial states and actions: same observations, rewards and terminations as
    Gymnasium's CartPole-v1 (float32 tolerance), all 16 copies stepped in one batch."""
    import gymnasium as gym
    from tensordict import TensorDict

    from deeprl.envs.cartpole import CartPoleEnv

    N, steps = 16, 200
    gyms = [gym.make("CartPole-v1").unwrapped for _ in range(N)]
    for i, g in enumerate(gyms):
        g.reset(seed=i)
    env = CartPoleEnv(N)
    env.reset()
    env.state = torch.tensor(np.array([g.state for g in gyms]), dtype=torch.float64)
    actions = torch.randint(0, 2, (steps, N), generator=torch.Generator().manual_seed(0))
    alive = torch.ones(N, dtype=torch.bool)
    compared = 0
    for t in range(steps):
        out = env.step(TensorDict({"action": torch.nn.functional.one_hot(actions[t], 2)}, batch_size=[N]))["next"]
        for i, g in enumerate(gyms):
            if not alive[i]:
                continue
            obs, reward, terminated, truncated, _ = g.step(int(actions[t, i]))
            assert torch.allclose(out["observation"][i], torch.as_tensor(obs), atol=1e-6), (t, i)
            assert out["reward"][i].item() == reward and out["terminated"][i].item() == terminated
            assert not out["truncated"][i].item()
            alive[i] = not terminated
            compared += 1
    assert compared > 16 * 15 and not alive.all()  # long enough, and terminations were compared


def test_torch_cartpole_truncates_at_500_and_cartpole_gym_is_gymnasiums():
    env = make_env("cartpole", num_envs=2, seed=0)
    assert env.base_env.max_steps == 500 and len(env.transform) == 0  # the env keeps its own books
    gym_env = make_env("cartpole_gym", num_envs=2, seed=0)
    check_env_specs(gym_env)
    assert type(gym_env.base_env).__name__ == "GymWrapper"
    assert gym_env.rollout(5)["next", "observation"].shape == (2, 5, 4)


@pytest.mark.parametrize("name", ["cartpole", "cartpole_gym"])
def test_cartpole_without_velocities_observes_the_position_and_the_angle_alone(name):
    from torchrl.envs.utils import step_mdp

    full, partial = make_env(name, num_envs=4, seed=3), make_env(name, num_envs=4, seed=3, velocities=False)
    assert partial.observation_spec["observation"].shape == (4, 2)
    td_full, td_partial = full.reset(), partial.reset()
    for t in range(8):  # alternating pushes: no pole falls this soon
        assert torch.equal(td_partial["observation"], td_full["observation"][:, [0, 2]]), t
        action = torch.nn.functional.one_hot(torch.tensor([t % 2, 1 - t % 2, t % 2, 1 - t % 2]), 2)
        td_full = step_mdp(full.step(td_full.set("action", action)))
        td_partial = step_mdp(partial.step(td_partial.set("action", action)))
    check_env_specs(partial)
    from deeprl.envs.render import cartpole_frame

    # an evaluation video draws the same cart and pole from [x, theta] as from the whole state
    assert np.array_equal(cartpole_frame(td_partial["observation"][0]), cartpole_frame(td_full["observation"][0]))


@pytest.mark.parametrize("name, limit", [("cartpole", 30), ("gridworld", 9), ("breakout", 25), ("catch", 5)])
def test_torch_envs_count_steps_and_returns_like_stepcounter_and_rewardsum(name, limit):
    """The torch envs' own step_count / episode_reward / truncated, checked against the rule
    StepCounter(limit) and RewardSum follow, through partial resets of some copies."""
    from torchrl.envs import RewardSum, StepCounter

    env = make_env(name, num_envs=6, seed=3, max_episode_steps=limit)
    check_env_specs(env)
    assert not any(isinstance(t, (RewardSum, StepCounter)) for t in env.transform)
    torch.manual_seed(0)
    rollout = env.rollout(4 * limit, break_when_any_done=False)
    steps = torch.zeros(6, dtype=torch.int64)
    ret = torch.zeros(6)
    for t in range(4 * limit):
        now, nxt = rollout[:, t], rollout[:, t]["next"]
        assert torch.equal(now["step_count"].squeeze(-1), steps) and torch.allclose(now["episode_reward"].squeeze(-1), ret)
        steps, ret = steps + 1, ret + nxt["reward"].squeeze(-1)
        assert torch.equal(nxt["step_count"].squeeze(-1), steps) and torch.allclose(nxt["episode_reward"].squeeze(-1), ret)
        truncated = steps >= limit
        assert torch.equal(nxt["truncated"].squeeze(-1), truncated)
        assert torch.equal(nxt["done"].squeeze(-1), truncated | nxt["terminated"].squeeze(-1))
        done = nxt["done"].squeeze(-1)
        steps, ret = torch.where(done, 0, steps), torch.where(done, 0.0, ret)
    assert rollout["next", "truncated"].any()  # the limit was reached
    if name != "catch":  # catch ends every 9 steps, after the limit of 5
        assert (rollout["next", "terminated"] & ~rollout["next", "truncated"]).any()  # and episodes ended on their own


def _every_env():
    """Each env name: the two that need an extra skip without it, naming it; atari (ale-py starts in
    seconds, not milliseconds) runs in the slow tier."""
    from deeprl.envs import ENVS

    marks = {"atari": [needs("atari"), pytest.mark.slow], "mujoco": [needs("mujoco")]}
    return [pytest.param(name, marks=marks.get(name, ())) for name in sorted(ENVS)]


@pytest.mark.parametrize("name", _every_env())
def test_make_env_builds_the_env_the_cli_trains_on(name):
    """make_env(name)'s defaults are the env config's (configs/env/<name>.yaml): the same specs (time
    limit, frame stack) and, seeded alike, the same random rollout (sticky actions, MDP parameters)."""
    from deeprl.algos import catalogue
    from deeprl.config.composition import compose
    from deeprl.envs.from_config import seeded_envs

    needed = {"gym": {"id": "Acrobot-v1"}}.get(name, {})  # env=gym has no default env: it takes the user's
    cfg = compose([f"env={name}", *(f"env.{k}={v}" for k, v in needed.items())], catalogue())
    cli_env, _ = seeded_envs(cfg)
    api_env = make_env(name, cfg.env.num_envs, seed=cfg.seed, **needed)
    assert api_env.specs == cli_env.specs
    rollouts = []
    for env in (cli_env, api_env):
        torch.manual_seed(0)  # the random actions
        rollouts.append(env.rollout(60, break_when_any_done=False))
    assert (rollouts[0] == rollouts[1]).all()


def test_make_env_and_the_env_config_share_their_defaults():
    from deeprl.config import env_defaults

    env = make_env("freeway")
    assert env.base_env.max_steps == env_defaults("freeway")["max_episode_steps"] == 3000  # not 1000
    assert env.base_env.sticky == 0.1
    assert make_env("freeway", max_episode_steps=7).base_env.max_steps == 7  # an argument still wins


def test_evaluation_envs_play_whole_episodes_in_the_tasks_own_rewards():
    """Training and deeprl.evaluate build their evaluation envs from the same parameters: no lost
    life ends an Atari evaluation episode, and no reward scale changes a MuJoCo return."""
    from deeprl.envs.from_config import evaluation_env_kwargs
    from deeprl.train import resolve_config

    atari = resolve_config(["algo=dqn", "env=atari", "env.life_loss_terminal=true"]).env
    mujoco = resolve_config(["algo=sac", "env=mujoco", "env.reward_scale=5", "env.normalize_observations=true"]).env
    assert evaluation_env_kwargs(atari)["life_loss_terminal"] is False
    assert evaluation_env_kwargs(mujoco) == {"id": "HalfCheetah-v5", "max_episode_steps": 1000,
                                             "normalize_observations": True, "reward_scale": 1.0}
