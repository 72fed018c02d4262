"""Real Atari through ale-py (the atari extra): the DQN preprocessing and a smoke run."""

import sys

import pytest
import torch
from conftest import needs, read_summary, require, run_cli

ale_py = require("atari")

from torchrl.data import OneHot  # noqa: E402
from torchrl.envs.utils import check_env_specs  # noqa: E402

from deeprl.config import ConfigError  # noqa: E402
from deeprl.envs import make_env  # noqa: E402

BACKENDS = ["ale_py", pytest.param("envpool", marks=needs("envpool"))]
FIRE = 1  # Breakout's and Space Invaders' minimal action sets: NOOP, FIRE, ...


def press(env, button: int):
    """A scripted policy: every copy presses ``button`` and lets go, by turns (a held FIRE may not
    serve Breakout's next ball); one-hot actions for ale-py, indices for EnvPool."""
    spec = env.action_spec

    def policy(tensordict):
        action = torch.where(tensordict["step_count"].squeeze(-1) % 2 == 0, button, 0)
        action = torch.nn.functional.one_hot(action, spec.shape[-1]) if isinstance(spec, OneHot) else action
        return tensordict.set("action", action)

    return policy


@pytest.mark.slow
def test_preprocessing_gives_stacked_84x84_frames_clipped_rewards_and_life_loss_terminals():
    env = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True)
    check_env_specs(env)
    rollout = env.rollout(200, break_when_any_done=False)
    obs = rollout["observation"]
    assert obs.shape == (2, 200, 4, 84, 84) and obs.dtype == torch.uint8
    assert set(rollout["next", "reward"].unique().tolist()) <= {-1.0, 0.0, 1.0}
    # a stack is the previous stack shifted by one frame, plus the new frame
    alive = ~rollout["next", "done"][0, :-1].squeeze(-1)
    assert torch.equal(rollout["observation"][0, 1:][alive][:, :3], rollout["observation"][0, :-1][alive][:, 1:])
    # random Breakout loses lives quickly: each lost life ends a training episode
    assert rollout["next", "terminated"].sum() >= 4
    eval_env = make_env("atari", 1, seed=0, id="ALE/Breakout-v5", life_loss_terminal=False)
    assert eval_env.rollout(200, break_when_any_done=False)["next", "terminated"].sum() <= 1  # five lives, one game


def test_a_game_that_needs_fire_starts_with_it_after_no_op_starts():
    """A policy that never presses FIRE: where the env presses it as the game starts, Breakout's ball is in
    play and the first life (a training episode) is lost; where it does not, the ball never comes, and no
    action of the env's own (the no-op starts: TorchRL's NoopResetEnv stepped random actions) launches it.
    EnvPool's backend passes env.fire_reset to its own use_fire_reset (docs/environments.md: how reliable)."""
    for fire_reset, a_life_lost in ((True, True), (False, False)):
        env = make_env("atari", 4, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True, fire_reset=fire_reset,
                       max_episode_steps=1000)
        rollout = env.rollout(150, press(env, 0), break_when_any_done=False)  # NOOP only
        assert rollout["next", "terminated"].any(-2).flatten().tolist() == [a_life_lost] * 4, fire_reset


@pytest.mark.slow
def test_dqn_smoke_on_atari_with_the_nature_cnn(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/Pong-v5", "env.num_envs=2",
                   "env.max_episode_steps=40", "total_frames=256", "algo.frames_per_batch=64", "algo.warmup_frames=64",
                   "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000", "eval.episodes=1",
                   "eval.interval_frames=128", "eval.video=true", f"hydra.run.dir={run_dir}", "progress=off")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["frames"] == 256 and summary["updates"] > 0
    assert (run_dir / "config.yaml").read_text().count("NatureCNN") == 1
    assert any((run_dir / "videos").glob("*.gif"))


@pytest.mark.slow
def test_a_parallel_env_gives_the_serial_pipeline_s_specs_and_repeats_itself():
    serial = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True)
    runs = []
    for _ in range(2):
        parallel = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", life_loss_terminal=True, parallel=True)
        assert parallel.full_observation_spec == serial.full_observation_spec
        assert parallel.full_done_spec == serial.full_done_spec and parallel.full_action_spec == serial.full_action_spec
        torch.manual_seed(0)
        runs.append(parallel.rollout(120, break_when_any_done=False))
        parallel.close()
    assert torch.equal(runs[0]["observation"], runs[1]["observation"])  # seeded: the same episodes again
    assert torch.equal(runs[0]["next", "terminated"], runs[1]["next", "terminated"])
    assert runs[0]["next", "terminated"].sum() >= 2  # life loss still ends training episodes in the workers
    # each copy's no-op starts draw from its own process's generator, so the episodes are not the serial env's


@pytest.mark.slow
def test_dqn_smoke_on_atari_with_parallel_copies(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/Pong-v5", "env.num_envs=2", "env.parallel=true",
                   "env.max_episode_steps=40", "total_frames=256", "algo.frames_per_batch=64",
                   "algo.warmup_frames=64", "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000",
                   "eval.episodes=1", "eval.interval_frames=128", "eval.video=false", f"hydra.run.dir={run_dir}",
                   "progress=off")
    assert proc.returncode == 0, proc.stderr
    assert read_summary(run_dir)["frames"] == 256


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_a_lost_life_ends_the_training_episode_and_the_game_goes_on_until_its_time_limit(backend):
    limit = 60  # agent steps per game; a Breakout life with the paddle still lasts ~20
    env = make_env("atari", 2, seed=0, id="ALE/Breakout-v5", backend=backend, life_loss_terminal=True,
                   max_episode_steps=limit)
    rollout = env.rollout(300, press(env, FIRE), break_when_any_done=False)
    for copy in rollout.unbind(0):
        ends = copy["next", "done"].squeeze(-1)
        lengths = copy["next", "step_count"][ends].flatten().tolist()
        truncated = copy["next", "truncated"][ends].flatten().tolist()
        assert copy["next", "terminated"][ends].flatten().tolist() == [not t for t in truncated]
        games, lives = [], []
        for length, time_up in zip(lengths, truncated):
            lives.append(length)
            if time_up:
                games.append(lives)
                lives = []
        # the limit counts the whole game, every life in it: a new game per life would never reach it
        assert len(games) >= 2 and max(len(lives) for lives in games) >= 2
        for lives in games:  # EnvPool: exactly; ale-py: the no-ops after each lost life count towards ALE's frame limit too
            assert limit - 9 * len(lives) <= sum(lives) <= limit, lives
    eval_env = make_env("atari", 1, seed=0, id="ALE/Breakout-v5", backend=backend, life_loss_terminal=False)
    episode = eval_env.rollout(300, press(eval_env, FIRE), break_when_any_done=False)
    ends = episode["next", "done"].squeeze(-1)
    assert 0 < ends.sum() <= 2 and episode["next", "step_count"][ends].min() > 90  # five lives, one episode


@pytest.mark.slow
def test_envpool_gives_the_ale_py_pipeline_s_observations_rewards_and_flags():
    require("envpool")
    envs = {backend: make_env("atari", 2, seed=0, id="ALE/Breakout-v5", backend=backend) for backend in ("ale_py", "envpool")}
    ale, pool = envs["ale_py"], envs["envpool"]
    check_env_specs(pool)
    assert pool.observation_spec["observation"] == ale.observation_spec["observation"]  # [2, 4, 84, 84] uint8 in 0..255
    assert pool.full_reward_spec["reward"].shape == ale.full_reward_spec["reward"].shape == (2, 1)
    for flag in ("done", "terminated", "truncated"):
        assert pool.full_done_spec[flag] == ale.full_done_spec[flag]
    assert pool.action_spec.space.n == ale.action_spec.shape[-1] == 4
    # the same first screen: a stack of one frame, grayscale and area-averaged alike (mean |difference| of 255)
    first = {backend: env.reset()["observation"][0].float() for backend, env in envs.items()}
    assert all(torch.equal(stack[0], stack[3]) for stack in first.values())
    assert (first["ale_py"] - first["envpool"]).abs().mean() < 3
    for backend in envs:  # Space Invaders pays 5 to 30 points an alien: clipped to +1
        env = make_env("atari", 2, seed=0, id="ALE/SpaceInvaders-v5", backend=backend)
        rollout = env.rollout(300, press(env, FIRE), break_when_any_done=False)
        assert set(rollout["next", "reward"].unique().tolist()) == {0.0, 1.0} and rollout["next", "reward"].sum() >= 5
        alive = ~rollout["next", "done"][0, :-1].squeeze(-1)  # a stack is the last one shifted, plus the new frame
        assert torch.equal(rollout["observation"][0, 1:][alive][:, :3], rollout["observation"][0, :-1][alive][:, 1:])


@pytest.mark.slow
def test_dqn_smoke_on_envpool_atari(tmp_path):
    require("envpool")
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.backend=envpool", "env.id=ALE/Pong-v5",
                   "env.num_envs=2", "env.max_episode_steps=40", "total_frames=256", "algo.frames_per_batch=64",
                   "algo.warmup_frames=64", "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000",
                   "eval.episodes=1", "eval.interval_frames=128", "eval.video=true", f"hydra.run.dir={run_dir}",
                   "progress=off")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["frames"] == 256 and summary["updates"] > 0
    assert any((run_dir / "videos").glob("*.gif"))


def test_without_envpool_installed_the_backend_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "envpool", None)  # import envpool now raises ImportError
    with pytest.raises(ConfigError, match=r"^env.backend: envpool needs EnvPool, which is not installed: pip install "
                                          r"-e '\.\[envpool\]'$"):
        make_env("atari", 1, id="ALE/Breakout-v5", backend="envpool")


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_the_default_evaluation_of_twenty_episodes_plays_on_both_backends(tmp_path, backend):
    # 20 evaluation copies whose games end at different steps (each its own no-op start): the rollout
    # stops stepping the finished ones, and TorchRL fills their places from the previous step
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/Breakout-v5", f"env.backend={backend}",
                   "env.num_envs=2", "env.max_episode_steps=40", "total_frames=128", "algo.frames_per_batch=64",
                   "algo.warmup_frames=64", "algo.batch_size=16", "algo.updates_per_batch=1", "algo.buffer_size=1000",
                   "eval.interval_frames=128", "eval.video=false", f"hydra.run.dir={run_dir}", "progress=off")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["eval_episodes"] == 20 and len(summary["eval_returns"]) == 20


@pytest.mark.parametrize("backend", ["ale_py", "envpool"])
def test_an_unknown_game_is_one_line_before_anything_is_built(tmp_path, backend):
    proc = run_cli("deeprl.train", "algo=dqn", "env=atari", "env.id=ALE/NoSuch-v5", f"env.backend={backend}", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl: error: env.id: expected an ALE id such as ALE/Pong-v5, got 'ALE/NoSuch-v5' "
                           "(NameNotFound: Environment `NoSuch` doesn't exist in namespace ALE.)\n")
    assert list(tmp_path.iterdir()) == []
