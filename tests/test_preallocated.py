"""deeprl's torch envs stepped on tensors (``BatchedEnv.auto_reset_step``, ``Rollout``) and
``collector.backend=preallocated``: the same trajectories and batches as TorchRL's step and collector,
compiled or not."""

import pytest
import torch
from conftest import read_summary, run_cli

from deeprl.algos import algorithms
from deeprl.config import ConfigError
from deeprl.envs import make_env
from deeprl.envs.batched import Rollout
from deeprl.loops import make_collector
from deeprl.train import resolve_config

# every kind of torch env: one-hot and continuous actions, a memory task, pixel games, a course MDP
ENVS = ["cartpole", "pendulum", "memory", "breakout", "asterix", "freeway", "seaquest", "space_invaders", "gridworld"]


def random_action(env, generator: torch.Generator) -> torch.Tensor:
    spec, n = env.action_spec, env.batch_size[0]
    if spec.dtype.is_floating_point:
        return (torch.rand(n, *spec.shape[1:], generator=generator) * 4 - 2).clamp(spec.space.low, spec.space.high)
    choice = torch.randint(spec.space.n, (n,), generator=generator)
    return torch.nn.functional.one_hot(choice, spec.space.n) if spec.shape[-1:] == (spec.space.n,) and spec.ndim == 2 else choice


@pytest.mark.parametrize("name", ENVS)
def test_auto_reset_step_plays_torchrls_step_and_maybe_reset(name):
    # 3 copies, so that many steps end no episode: a restart must draw from the env's generator only when TorchRL's does
    limit = {"max_episode_steps": 100} if name == "freeway" else {}  # Freeway's own episodes last 2,500 steps
    torchrl_env, tensor_env = make_env(name, 3, seed=7, **limit), make_env(name, 3, seed=7, **limit).base_env
    td, _ = torchrl_env.reset(), tensor_env.reset()
    actions = torch.Generator().manual_seed(0)
    ended = 0
    for _ in range(450):  # past two of Pendulum's 200-step time limits
        action = random_action(tensor_env, actions)
        td["action"] = action
        step, td = torchrl_env.step_and_maybe_reset(td)
        mine = tensor_env.auto_reset_step(action)
        for key in ("reward", "terminated", "truncated", "episode_reward", "step_count"):
            assert torch.equal(getattr(mine, key), step["next", key]), key
        for key, value in mine.observations.items():
            assert torch.equal(value, step["next", key]), key
            assert torch.equal(mine.restarted[key], td[key]), key  # what the policy sees next, a fresh start's where one ended
        ended += int(step["next", "done"].sum())
    assert ended > 3  # the resets were exercised


def _agent(algo: str, env: str, *overrides: str):
    cfg = resolve_config([f"algo={algo}", f"env={env}", "env.num_envs=4", *overrides])
    cls = algorithms()[algo]
    torch.manual_seed(0)
    return cls(cfg, cls.make_train_env(cfg, num_envs=4, seed=0)), cfg


@pytest.mark.parametrize("algo, env", [("ppo", "cartpole"), ("ppo", "breakout"), ("pqn", "breakout"), ("dqn", "cartpole"),
                                       ("sac", "pendulum")])
def test_the_preallocated_collector_gives_torchrls_batches(algo, env):
    batches = {}
    on_policy = algo in ("ppo", "pqn")
    keys = ["algo.minibatch_size=64"] if on_policy else ["algo.warmup_frames=64"]  # off-policy: one batch of random actions
    for backend in ("local", "preallocated"):
        agent, cfg = _agent(algo, env, "algo.frames_per_batch=64", *keys, f"collector.backend={backend}")
        train_env = agent.make_train_env(cfg, num_envs=4, seed=0)
        policy = agent.collection_policy() if on_policy else agent.behaviour_policy()
        collector = make_collector(cfg, train_env, policy, 192, init_random_frames=None if on_policy else 64)
        torch.manual_seed(1)  # the policy's sampling (TorchRL's collector draws once as it is built: a dry run of the policy)
        batches[backend] = [batch.clone() for batch in collector]
        collector.shutdown()
    torchrl, mine = batches["local"], batches["preallocated"]
    assert len(mine) == len(torchrl) == 3 and mine[0].batch_size == torchrl[0].batch_size == (4, 16)
    for a, b in zip(torchrl, mine):
        assert set(a.keys(True, True)) - set(b.keys(True, True)) == {("collector", "traj_ids")}
        for key in b.keys(True, True):
            assert torch.equal(a[key], b[key]), key


def test_a_rollout_goes_on_where_the_last_stopped_over_the_same_buffers():
    env = make_env("cartpole", 4, seed=0).base_env
    rollout = Rollout(env, 8)
    first = rollout.collect(lambda observations: torch.nn.functional.one_hot(torch.zeros(4, dtype=torch.long), 2))
    last_observation = first["next", "observation"][:, -1].clone()
    done = first["next", "done"][:, -1, 0].clone()
    second = rollout.collect(lambda observations: torch.nn.functional.one_hot(torch.ones(4, dtype=torch.long), 2))
    assert second["observation"].data_ptr() == first["observation"].data_ptr()  # the same buffers
    live = ~done
    assert torch.equal(second["observation"][live, 0], last_observation[live])
    assert (second["action"][..., 1] == 1).all()


@pytest.mark.parametrize("overrides, message", [
    (["collector.backend=preallocated", "env=cartpole_gym"], "collector.backend: preallocated steps deeprl's torch envs"),
    (["collector.backend=preallocated", "collector.workers=2"], "collector.workers: preallocated steps every copy in the"),
    (["collector.backend=preallocated", "env=breakout", "env.frame_stack=2"], "env.frame_stack: collector.backend=preallocated"),
    (["collector.backend=preallocated", "algo=qlearning", "env=gridworld"], "collector.backend: the tabular algo 'qlearning'"),
])
def test_bad_preallocated_settings_are_refused_in_one_line(overrides, message):
    with pytest.raises(ConfigError) as err:
        resolve_config(overrides)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_an_env_with_transforms_is_refused_in_one_line_by_the_preallocated_collector():
    # Ornstein-Uhlenbeck exploration restarts its process at each episode's start: TorchRL's InitTracker marks it
    agent, cfg = _agent("td3", "pendulum", "algo.exploration=ornstein_uhlenbeck", "collector.backend=preallocated")
    with pytest.raises(ConfigError, match=r"collector.backend: expected local for this env, got preallocated \(its "
                                          r"transforms \(InitTracker\)"):
        make_collector(cfg, agent.make_train_env(cfg, num_envs=4, seed=0), agent.behaviour_policy(), 64)


def test_ppo_trains_with_the_preallocated_collector(tmp_path):
    proc = run_cli("deeprl.train", "algo=ppo", "env=cartpole", "collector.backend=preallocated", "total_frames=2048",
                   "eval.interval_frames=1024", "eval.episodes=2", "eval.video=false", "progress=off",
                   f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(tmp_path / "run")["frames"] == 2048


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cartpole", "breakout"])
def test_the_compiled_math_steps_the_eager_trajectory(name):
    eager, compiled = make_env(name, 16, seed=3).base_env, make_env(name, 16, seed=3).base_env.compile_math()
    eager.reset(), compiled.reset()
    actions = torch.Generator().manual_seed(0)
    for _ in range(200):
        action = random_action(eager, actions)
        a, b = eager.auto_reset_step(action), compiled.auto_reset_step(action)
        for key in ("reward", "terminated", "truncated", "episode_reward", "step_count"):
            assert torch.equal(getattr(a, key), getattr(b, key)), key
        for key, value in a.restarted.items():  # float64 states, float32 observations: the same to rounding
            torch.testing.assert_close(b.restarted[key], value, rtol=0, atol=1e-6)
