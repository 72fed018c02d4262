"""env=gym: any Gymnasium env by id, or the user's own by its factory (env.make), from the command line
and from deeprl.learn; the keys its spec fills, the spaces each algorithm takes, and the one-line refusals."""

import json

import numpy as np
import pytest
import torch
import user_envs
from conftest import require, run_cli, tiny_with

import deeprl
from deeprl.config import ConfigError
from deeprl.envs import make_env
from deeprl.train import resolve_config

ON_POLICY = ["total_frames=256", "algo.frames_per_batch=64", "algo.minibatch_size=32", "algo.epochs=1", "eval.episodes=2",
             "eval.interval_frames=128", "checkpoint.interval_frames=128", "logger=none", "progress=lines", "env.num_envs=2"]


def test_an_id_takes_its_time_limit_and_its_solved_return_from_its_spec_unless_a_key_sets_them():
    env = resolve_config(["algo=ppo", "env=gym", "env.id=Acrobot-v1"]).env
    assert (env.max_episode_steps, env.solved_return) == (500, -100.0)  # Gymnasium's registration of Acrobot-v1
    env = resolve_config(["algo=ppo", "env=gym", "env.id=Acrobot-v1", "env.max_episode_steps=50", "env.solved_return=-60"]).env
    assert (env.max_episode_steps, env.solved_return) == (50, -60.0)
    assert resolve_config(["algo=sac", "env=gym", "env.id=Pendulum-v1"]).env.solved_return is None  # its spec has none


@pytest.mark.parametrize("overrides, message", [
    (["env.id=Acrobot-v2"], "env.id: expected a registered Gymnasium id, got 'Acrobot-v2' (VersionNotFound: Environment "
                            "version `v2` for environment `Acrobot` doesn't exist. It provides versioned environments: "
                            "[ `v1` ].); the closest: Acrobot-v1"),
    (["env.id=MiniGrid-Empty-5x5-v0"], "env.id: expected a registered Gymnasium id, got 'MiniGrid-Empty-5x5-v0' "
                                       "(NameNotFound: Environment `MiniGrid-Empty-5x5` doesn't exist.); an id another "
                                       "package registers needs it imported first: env.imports=<module>"),
    (["env.id=Acrobot-v1", "env.imports=not_a_module"], "env.imports: cannot import 'not_a_module' (ModuleNotFoundError: "
                                                        "No module named 'not_a_module'); is its package installed?"),
    ([], "env.id: env=gym needs either env.id (a registered Gymnasium id, such as Acrobot-v1) or env.make (module:function "
         "of your own env), got env.id=None and env.make=None"),
    (["env.id=Acrobot-v1", "env.make=user_envs:Corridor"], "env.id: env=gym needs either env.id (a registered Gymnasium id, "
                                                           "such as Acrobot-v1) or env.make (module:function of your own env), "
                                                           "got env.id='Acrobot-v1' and env.make='user_envs:Corridor'"),
    (["env.make=user_envs"], "env.make: expected module:function, a factory that returns a gymnasium.Env, got 'user_envs'"),
    (["env.make=user_envs:Nowhere"], "env.make: 'user_envs' has no 'Nowhere'"),
    (["env.make=user_envs:Corridor"], "env.max_episode_steps: the env user_envs:Corridor makes has no time limit in its "
                                      "spec; expected an integer >= 1 (the truncation of its episodes), got null"),
    (["env.make=user_envs:broken", "env.max_episode_steps=9"], "env.make: user_envs:broken(...) raised RuntimeError: the "
                                                               "simulator's licence file is missing"),
    (["env.id=Acrobot-v1", "env.kwargs=3"], "env.kwargs: expected a mapping of names to values, got 3"),
])
def test_what_env_gym_refuses_before_anything_is_built_is_one_line(overrides, message):
    with pytest.raises(ConfigError) as err:
        resolve_config(["algo=ppo", "env=gym", *overrides])
    assert str(err.value) == message


def test_kwargs_reach_gym_make_and_the_copies_step_alike_in_sync_and_async_vector_envs():
    rollouts = []
    for vectorization in ("sync", "async"):
        env = make_env("gym", 3, seed=1, id="Pendulum-v1", kwargs={"g": 3.0}, vectorization=vectorization)
        torch.manual_seed(0)
        rollouts.append(env.rollout(30, break_when_any_done=False))
        env.close()
    assert torch.equal(rollouts[0]["next", "observation"], rollouts[1]["next", "observation"])
    # g reached the env: the same actions under Gymnasium's default gravity (10) end elsewhere
    default = make_env("gym", 3, seed=1, id="Pendulum-v1")
    torch.manual_seed(0)
    assert not torch.allclose(default.rollout(30, break_when_any_done=False)["next", "observation"],
                              rollouts[0]["next", "observation"])


def test_a_truncated_step_is_not_terminated_and_carries_the_true_final_observation():
    """Walking right in a corridor too long to finish, each copy truncates at env.max_episode_steps
    with terminated false, and its ("next", "observation") there is the cell it reached, not the
    next episode's first observation (which the following step starts from)."""
    from tensordict.nn import TensorDictModule

    limit, length = 7, 100
    env = make_env("gym", 2, seed=3, make="user_envs:Corridor", kwargs={"length": length}, max_episode_steps=limit)
    right = TensorDictModule(lambda obs: torch.tensor([0, 1]).expand(obs.shape[0], 2), ["observation"], ["action"])
    rollout = env.rollout(limit + 3, right, break_when_any_done=False)
    truncated, terminated = rollout["next", "truncated"].squeeze(-1), rollout["next", "terminated"].squeeze(-1)
    assert truncated[:, limit - 1].all() and not truncated[:, :limit - 1].any() and not terminated.any()
    assert torch.equal(rollout["next", "step_count"].squeeze(-1)[:, limit - 1], torch.tensor([limit, limit]))
    assert torch.allclose(rollout["next", "observation"][:, limit - 1], torch.full((2, 1), limit / length))
    assert torch.equal(rollout["observation"][:, limit], torch.zeros(2, 1))  # the next episode began


def test_a_torchrl_env_of_the_users_is_batched_and_truncated_at_max_episode_steps():
    from tensordict.nn import TensorDictModule

    for normalize_rewards in (False, True):  # the reward scaler's books count the steps there
        env = make_env("gym", 2, seed=0, make="user_envs:TorchCorridor", kwargs={"length": 100}, max_episode_steps=5,
                       normalize_rewards=normalize_rewards)
        right = TensorDictModule(lambda obs: torch.ones(obs.shape[0], dtype=torch.int64), ["observation"], ["action"])
        rollout = env.rollout(12, right, break_when_any_done=False)
        truncated = rollout["next", "truncated"].squeeze(-1)
        assert truncated[:, 4].all() and truncated[:, 9].all() and int(truncated.sum()) == 4, normalize_rewards
        assert not rollout["next", "terminated"].any()
        assert torch.allclose(rollout["next", "observation"][:, 4, 0], torch.tensor(0.05))  # the cell it reached, then a new episode
        assert rollout["observation"][:, 5, 0].tolist() == [0.0, 0.0]


def test_an_algorithm_without_the_envs_actions_is_refused_as_the_env_is_built_naming_those_that_take_them(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", "env=gym", "env.id=Pendulum-v1", f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == ("deeprl: error: env: dqn needs discrete actions; gym (Pendulum-v1)'s action space is "
                           "Box(-2, 2, (1,), float32): use a2c, gail, ppo, recurrent_ppo, reinforce, sac, td3\n")
    assert not run_dir.exists()


@pytest.mark.parametrize("env, message", [
    ("Unbounded", "env: gym (user_envs:Unbounded)'s action space is Box(-inf, inf, (1,), float32), which no algorithm "
                  "here takes; bound it in env.make's factory (gymnasium.wrappers.ClipAction, RescaleAction)"),
])
def test_a_space_no_algorithm_takes_is_one_line_and_nothing_is_written(tmp_path, env, message):
    run_dir = tmp_path / "run"
    with pytest.raises(ConfigError) as err:
        deeprl.learn("ppo", env=getattr(user_envs, env), overrides=[*ON_POLICY, "env.max_episode_steps=20"], run_dir=run_dir)
    assert str(err.value) == message and not run_dir.exists()


def test_the_users_factory_that_raises_is_one_line_and_nothing_is_written(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=ppo", "env=gym", "env.make=user_envs:broken", "env.max_episode_steps=9",
                   f"hydra.run.dir={run_dir}", cwd=tmp_path)
    assert (proc.returncode, proc.stderr) == (2, "deeprl: error: env.make: user_envs:broken(...) raised RuntimeError: the "
                                                 "simulator's licence file is missing\n")
    assert not run_dir.exists()


def test_the_users_env_trains_from_the_command_line_and_evaluates_and_resumes_only_trusted(tmp_path):
    """``env.make`` names code: the run's directory runs it again only with --trust-run-code."""
    run_dir = tmp_path / "run"
    args = ["algo=ppo", "env=gym", "env.make=user_envs:corridor_with_a_time_limit", "env.kwargs.length=3",
            "env.max_episode_steps=30", *ON_POLICY, f"hydra.run.dir={run_dir}"]
    proc = run_cli("deeprl.train", *args, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "deeprl: ppo on gym (user_envs:corridor_with_a_time_limit), seed 0, 256 frames" in proc.stdout
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["frames"] == 256
    refused = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", cwd=tmp_path)
    assert (refused.returncode, refused.stderr) == (2, f"deeprl: error: env.make: {run_dir}/config.yaml names code to "
                                                       "import ('user_envs:corridor_with_a_time_limit'); a run directory's "
                                                       "config runs it only if you trust the directory: --trust-run-code\n")
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=320", cwd=tmp_path)
    assert resumed.returncode == 2 and "env.make:" in resumed.stderr and "--trust-run-code" in resumed.stderr
    trusted = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--trust-run-code", cwd=tmp_path)
    assert trusted.returncode == 0, trusted.stderr
    # the greedy return is a corridor's: -0.1 a step, +1 at the end of 3 cells, at worst the whole limit of 30 steps
    mean = float(trusted.stdout.split("mean return ")[1].split()[0])
    assert mean == pytest.approx(0.8) or -3.0 <= mean < 0.8


def test_imports_name_code_and_a_run_directory_naming_them_needs_trust(tmp_path):
    from deeprl.config.files import run_config

    run_dir = tmp_path / "run"
    run_dir.mkdir()
    cfg = resolve_config(["algo=ppo", "env=gym", "env.id=Acrobot-v1", "env.imports=user_envs"])
    from omegaconf import OmegaConf

    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
    with pytest.raises(ConfigError, match=r"^env.imports: .*names code to import \('user_envs'\); a run directory's config "
                                          r"runs it only if you trust the directory: --trust-run-code$"):
        run_config(run_dir)
    assert run_config(run_dir, trust_run_code=True).env.imports == "user_envs"


def test_an_ids_tuned_config_applies_by_its_gymnasium_id_and_the_command_line_overrides_it():
    cfg = resolve_config(["algo=dqn", "env=gym", "env.id=Acrobot-v1"])  # configs/tuned/dqn-Acrobot-v1.yaml
    assert (cfg.total_frames, cfg.algo.lr, cfg.algo.target_update, list(cfg.network.hidden_sizes)) == (100000, 0.00063, "hard", [256, 256])
    cfg = resolve_config(["algo=dqn", "env=gym", "env.id=Acrobot-v1", "algo.lr=0.01", "env.num_envs=2"])
    assert (cfg.algo.lr, cfg.env.num_envs, cfg.algo.batch_size) == (0.01, 2, 128)
    untuned = resolve_config(["algo=dqn", "env=gym", "env.id=CartPole-v1"])  # no tuned/dqn-CartPole-v1.yaml: the defaults
    assert (untuned.total_frames, untuned.algo.lr) == (50000, 0.001)
    sac = resolve_config(["algo=sac", "env=gym", "env.id=Acrobot-v1"])  # another algorithm's file does not apply
    assert sac.total_frames == 50000


def test_a_sweep_over_ids_with_different_tuned_configs_is_one_line():
    # Hydra's app composes every point of a sweep with the same group choices
    proc = run_cli("deeprl.train", "-m", "algo=dqn", "env=gym", "env.id=Acrobot-v1,CartPole-v1", "total_frames=2048")
    assert proc.returncode == 2 and proc.stderr == ("deeprl: error: env.id: a sweep's env=gym ids take different tuned configs "
                                                   "or networks (none and tuned=dqn-Acrobot-v1); sweep one id at a time\n")


def test_wrappers_go_around_each_copy_integer_observations_become_floats_and_a_run_naming_them_needs_trust(tmp_path):
    from omegaconf import OmegaConf

    from deeprl.config.files import run_config

    env = make_env("gym", 2, seed=0, make="user_envs:Corridor", kwargs={"length": 5}, max_episode_steps=9,
                   wrappers="user_envs:CellIndex")
    td = env.reset()
    assert td["observation"].dtype == torch.float32 and td["observation"].tolist() == [[0.0, 5.0], [0.0, 5.0]]
    td = env.rand_step(td)
    assert set(td["next", "observation"][:, 0].tolist()) <= {0.0, 1.0} and td["next", "observation"][:, 1].tolist() == [5.0, 5.0]
    env.close()
    for wrappers, message in [("user_envs:Nowhere", "env.wrappers: 'user_envs' has no 'Nowhere'"),
                              ("user_envs", "env.wrappers: expected module:Class, a Gymnasium wrapper, got 'user_envs'")]:
        with pytest.raises(ConfigError) as err:
            resolve_config(["algo=ppo", "env=gym", "env.id=Acrobot-v1", f"env.wrappers={wrappers}"])
        assert str(err.value) == message
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    cfg = resolve_config(["algo=ppo", "env=gym", "env.make=user_envs:Corridor", "env.max_episode_steps=9",
                          "env.wrappers=user_envs:CellIndex"])
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
    with pytest.raises(ConfigError, match=r"^env.make: "):
        run_config(run_dir)
    cfg.env.make = None
    cfg.env.id = "Acrobot-v1"
    (run_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
    with pytest.raises(ConfigError, match=r"^env.wrappers: .*names code to import \('user_envs:CellIndex'\); a run "
                                          r"directory's config runs it only if you trust the directory: --trust-run-code$"):
        run_config(run_dir)


@pytest.mark.parametrize("given", ["class", "factory", "instance", "id"])
def test_learn_takes_the_users_env_as_a_class_a_factory_an_instance_or_an_id(tmp_path, given):
    env = {"class": user_envs.Corridor, "factory": user_envs.corridor_with_a_time_limit,
           "instance": user_envs.Corridor(length=2), "id": "Acrobot-v1"}[given]
    summary = deeprl.learn("ppo", env=env, overrides=[*ON_POLICY, "env.max_episode_steps=25"], run_dir=tmp_path / "run")
    recorded = (tmp_path / "run" / "config.yaml").read_text()
    assert summary["frames"] == 256
    if given == "id":
        assert "id: Acrobot-v1" in recorded
    else:
        path = {"class": "user_envs:Corridor", "factory": "user_envs:corridor_with_a_time_limit",
                "instance": "user_envs:Corridor"}[given]
        assert f"make: {path}" in recorded
    if given == "instance":  # deep-copied: its length of 2, not the class's default 4; the best return is 1 - 0.1
        assert summary["eval_return_mean"] <= 0.9 + 1e-6


def test_an_env_kwargs_key_is_added_without_a_plus():
    cfg = resolve_config(["algo=ppo", "env=gym", "env.id=Pendulum-v1", "env.kwargs.g=3.0", "+env.kwargs.render_mode=null"])
    assert dict(cfg.env.kwargs) == {"g": 3.0, "render_mode": None}


def test_a_tiny_dqn_trains_on_a_gymnasium_id(tmp_path):
    summary = deeprl.learn("dqn", env="Acrobot-v1", overrides=tiny_with("logger=none", "env.max_episode_steps=40"),
                           run_dir=tmp_path / "run")
    assert summary["frames"] == 512 and summary["env"] == "gym"


def test_an_image_env_is_c_h_w_floats_grayed_and_stacked_as_its_keys_ask():
    env = make_env("gym", 2, seed=0, make="user_envs:Colours", max_episode_steps=10)
    first = env.reset()["observation"]
    assert first.shape == (2, 3, 40, 40) and first.dtype == torch.float32
    assert set(first.unique().tolist()) == {0.0, 1.0}  # 255 -> 1, in one channel: red (0) or blue (2)
    assert torch.equal(first.amax((2, 3)).sum(1), torch.ones(2))
    gray = make_env("gym", 2, seed=0, make="user_envs:Colours", max_episode_steps=10, grayscale=True).reset()["observation"]
    assert gray.shape == (2, 1, 40, 40)
    assert torch.allclose(gray[:, 0], (first * torch.tensor([0.299, 0.587, 0.114])[:, None, None]).sum(1), atol=1e-5)
    stacked = make_env("gym", 2, seed=0, make="user_envs:Colours", max_episode_steps=10, frame_stack=4).reset()["observation"]
    assert stacked.shape == (2, 12, 40, 40) and torch.equal(stacked[:, :3], stacked[:, 9:])  # a reset repeats its frame


@pytest.mark.parametrize("side, extra, network", [(40, [], "deeprl.nets.NatureCNN"), (10, [], "deeprl.nets.MinAtarCNN"),
                                                  (40, ["network=mlp"], "deeprl.nets.MLP")])
def test_an_image_env_defaults_to_a_cnn_and_a_given_network_stands(side, extra, network):
    cfg = resolve_config(["algo=dqn", "env=gym", "env.make=user_envs:Colours", f"env.kwargs.side={side}",
                          "env.max_episode_steps=10", *extra])
    assert cfg.network._target_ == network


def test_a_cnn_policy_trained_on_images_acts_on_the_raw_frame(tmp_path):
    deeprl.learn("dqn", env=user_envs.Colours, overrides=tiny_with("logger=none", "env.max_episode_steps=10",
                                                                   "env.kwargs.side=12", "eval.video=false"),
                 run_dir=tmp_path / "run")
    agent = deeprl.load(tmp_path / "run", trust_run_code=True)
    raw = user_envs.Colours(side=12)
    frame, _ = raw.reset(seed=0)
    frames = np.stack([frame, raw.step(0)[0], raw.step(0)[0]])
    batch = torch.from_numpy(frames).permute(0, 3, 1, 2).float() / 255  # the env's own transform, by hand
    assert agent.act(frames).tolist() == agent.act(batch).tolist() == [int(agent.act(f)) for f in frames]


def test_a_multidiscrete_action_space_trains_the_policy_gradient_family_with_a_factorised_categorical(tmp_path):
    """pi(a|s) = prod_i pi_i(a_i|s) by hand on a small case (log-probability and entropy: the sums of
    the sub-actions'), then PPO learns ManyButtons' corridor (its best return: 1 - 3 x 0.1), and
    deeprl.load's agent gives the sub-actions as indices; DQN is refused naming the algorithms that take it."""
    from deeprl.nets.actor_critic import FactorisedCategorical

    logits = torch.tensor([[0.0, 1.0, 2.0, -1.0, 0.5]])
    dist = FactorisedCategorical(logits, (3, 2))
    action = torch.tensor([[2, 1]])
    first, second = logits[0, :3], logits[0, 3:]
    assert torch.allclose(dist.log_prob(action), (first.log_softmax(0)[2] + second.log_softmax(0)[1]).reshape(1))
    entropy = sum(-(p.softmax(0) * p.log_softmax(0)).sum() for p in (first, second))
    assert torch.allclose(dist.entropy(), entropy.reshape(1)) and torch.equal(dist.mode, torch.tensor([[2, 1]]))
    summary = deeprl.learn("ppo", env=user_envs.ManyButtons, overrides=[*ON_POLICY, "total_frames=4096",
                                                                        "env.max_episode_steps=20"], run_dir=tmp_path / "run")
    assert summary["eval_return_mean"] == pytest.approx(0.7)
    agent = deeprl.load(tmp_path / "run", trust_run_code=True)
    assert agent.act(np.array([0.0], np.float32)).shape == (2,)
    exported = run_cli("deeprl.export", str(tmp_path / "run"), "--format", "torchscript", "--trust-run-code", cwd=tmp_path)
    assert exported.returncode == 0, exported.stderr
    assert ("-> action [batch, 2] int64, indices, one per sub-action, as gymnasium.spaces.MultiDiscrete takes them: "
            "env.step(action[0])") in exported.stdout
    policy = torch.jit.load(str(tmp_path / "run" / "export" / "policy.pt"))
    observations = torch.tensor([[0.0], [0.25], [0.5], [0.75]])
    assert policy(observations).tolist() == agent.act(observations).tolist()
    with pytest.raises(ConfigError, match=r"^env: dqn needs discrete actions; gym \(user_envs:ManyButtons\)'s action "
                                          r"space is MultiDiscrete\(\[2, 2\]\): use a2c, ppo, reinforce$"):
        deeprl.learn("dqn", env=user_envs.ManyButtons, overrides=["env.max_episode_steps=20"], run_dir=tmp_path / "dqn")


def test_return_scaling_divides_by_the_running_std_of_the_discounted_return_as_sb3_computes_it():
    """Two copies, rewards by hand: each step's scaled reward is r / sqrt(Var[G] + 1e-8) with the
    variance pooled over every return so far (SB3's RunningMeanStd from its prior count 1e-4), the
    return reset where an episode ended, and nothing updated once frozen."""
    from tensordict import TensorDict

    from deeprl.envs.normalisation import ReturnScaling

    scaling = ReturnScaling(2, gamma=0.5)
    rewards = [[1.0, -2.0], [3.0, 0.5], [-1.0, 4.0]]
    dones = [[False, True], [False, False], [True, False]]
    returns, seen = np.zeros(2), []
    mean, var, count = 0.0, 1.0, 1e-4
    for reward, done in zip(rewards, dones):
        returns = returns * 0.5 + np.array(reward)
        seen.append(returns.copy())
        batch_mean, batch_var, n = returns.mean(), returns.var(), 2
        total = count + n
        delta = batch_mean - mean
        var = (var * count + batch_var * n + delta ** 2 * count * n / total) / total
        mean, count = mean + delta * n / total, total
        out = scaling._step(TensorDict(), TensorDict(reward=torch.tensor(reward).reshape(2, 1),
                                                     done=torch.tensor(done).reshape(2, 1), batch_size=[2]))
        assert torch.allclose(out["reward"].reshape(-1).double(), torch.tensor(reward, dtype=torch.float64) / np.sqrt(var + 1e-8))
        returns = np.where(done, 0.0, returns)
    assert np.isclose(float(scaling.var), var) and float(scaling.count) == pytest.approx(6 + 1e-4)
    scaling.frozen = True
    scaling._step(TensorDict(), TensorDict(reward=torch.ones(2, 1), done=torch.zeros(2, 1, dtype=torch.bool), batch_size=[2]))
    assert np.isclose(float(scaling.var), var)


def test_a_reward_normalising_run_logs_the_tasks_returns_and_resumes_its_statistics(tmp_path):
    """The statistics are in every checkpoint: a resumed run goes on counting from them (one return
    per copy per step: the count is the frames so far), not from the prior."""
    from deeprl.envs.normalisation import ReturnScaling
    from deeprl.run.checkpoints import Checkpoint

    def saved_statistics(frames: int) -> ReturnScaling:
        statistics = ReturnScaling(2)
        path = run_dir / "checkpoints" / f"checkpoint-{frames:012d}"
        Checkpoint(reward_statistics=statistics).load(path, components={"reward_statistics"})
        return statistics

    run_dir = tmp_path / "run"
    overrides = [*ON_POLICY, "env.normalize_rewards=true", "env.max_episode_steps=50"]
    summary = deeprl.learn("ppo", env="Pendulum-v1", overrides=overrides, run_dir=run_dir)
    assert summary["eval_return_mean"] < -50  # Pendulum's own units (-16 at worst a step), not the scaled reward's
    assert float(saved_statistics(256).count) == pytest.approx(256 + 1e-4)
    resumed = deeprl.learn("ppo", env="Pendulum-v1", overrides=[f"resume={run_dir}", "total_frames=384"], run_dir=run_dir)
    assert resumed["frames"] == 384 and float(saved_statistics(384).count) == pytest.approx(384 + 1e-4)


def test_minigrids_tuned_config_trains_through_its_wrapper_and_its_run_evaluates_only_trusted(tmp_path):
    require("minigrid")
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=ppo", "env=gym", "env.id=MiniGrid-DoorKey-5x5-v0", "total_frames=2048",
                   "env.num_envs=2", "algo.frames_per_batch=256", "eval.episodes=2", "eval.interval_frames=1024",
                   "logger=none", "eval.video=false", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    cfg = (run_dir / "config.yaml").read_text()  # configs/tuned/ppo-MiniGrid-DoorKey-5x5-v0.yaml's keys, recorded
    assert "wrappers: minigrid.wrappers:FlatObsWrapper" in cfg and "imports: minigrid" in cfg and "max_episode_steps: 250" in cfg
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert proc.returncode == 2 and proc.stderr.startswith("deeprl: error: env.imports: ")
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--trust-run-code")
    assert proc.returncode == 0, proc.stderr


def test_a_box2d_id_without_box2d_installed_is_one_line_naming_the_extra(monkeypatch):
    import sys

    from deeprl.config.gym_ids import made_env

    monkeypatch.setitem(sys.modules, "Box2D", None)  # as without the box2d extra: importing it raises ImportError
    for name in [m for m in sys.modules if m.startswith("gymnasium.envs.box2d")]:
        monkeypatch.delitem(sys.modules, name)
    with pytest.raises(ConfigError) as err:
        made_env("LunarLander-v3", None, {}, None)
    assert str(err.value).startswith("env.id: gym.make('LunarLander-v3') raised DependencyNotInstalled: ")
    assert str(err.value).endswith("; pip install 'deeprl[box2d]'") and "\n" not in str(err.value)


def test_a_dict_with_an_image_part_defaults_to_a_cnn_beside_the_other_parts_which_reads_them_apart():
    from deeprl.nets import ImageAndVector

    cfg = resolve_config(["algo=ppo", "env=gym", "env.make=user_envs:ColourAndFlip", "env.max_episode_steps=10"])
    assert cfg.network._target_ == "deeprl.nets.ImageAndVector" and list(cfg.network.image_shape) == [6, 6, 3]
    given = resolve_config(["algo=ppo", "env=gym", "env.make=user_envs:ColourAndFlip", "env.max_episode_steps=10", "network=mlp"])
    assert given.network._target_ == "deeprl.nets.MLP"
    # the vector: the image's H x W x C numbers as Gymnasium orders them, then the coin one-hot
    env = make_env("gym", 3, seed=4, make="user_envs:ColourAndFlip", max_episode_steps=10)
    obs = env.reset()["observation"]
    assert obs.shape == (3, 6 * 6 * 3 + 2) and torch.equal(obs[:, -2:].sum(-1), torch.ones(3))
    torch.manual_seed(0)
    net = ImageAndVector([110], 2, image_shape=[6, 6, 3])
    picture = obs[:, :108].reshape(3, 6, 6, 3).permute(0, 3, 1, 2) / 255  # N, C, H, W
    assert torch.allclose(net(obs), net.head(torch.cat([net.conv(picture), obs[:, 108:]], -1)))
    # read back as drawn: each picture is all red or all blue, never green (a wrong order would mix the channels)
    assert torch.equal(picture[:, 1], torch.zeros(3, 6, 6))
    assert all(set(picture[i, 0].unique().tolist()) | set(picture[i, 2].unique().tolist()) == {0.0, 1.0}
               and picture[i, 0].unique().numel() == 1 for i in range(3))
    with pytest.raises(ConfigError, match=r"^network.image_shape: expected the image part's \[height, width, channels\], got None$"):
        ImageAndVector([110], 2)


@pytest.mark.parametrize("key", ["env.grayscale=true", "env.frame_stack=4"])
def test_an_image_key_on_an_env_without_an_image_observation_is_one_line(tmp_path, key):
    proc = run_cli("deeprl.train", "algo=ppo", "env=gym", "env.make=user_envs:ColourAndFlip", "env.max_episode_steps=10",
                   key, *ON_POLICY, f"hydra.run.dir={tmp_path / 'run'}")
    name = key.split("=")[0]
    assert proc.returncode == 2 and proc.stderr == (f"deeprl: error: {name}: transforms an image observation (H x W x C uint8); "
                                                   "this env's observation is [110] float32 (a Dict's image part is taken "
                                                   "as drawn)\n")
    assert not (tmp_path / "run").exists()


@pytest.mark.slow
def test_ppo_reads_both_parts_of_a_dict_with_an_image_and_the_loaded_agent_acts_on_the_dict(tmp_path):
    """Reading the picture alone scores 5 of 10 on average (the coin flips the answer): 10 needs both parts."""
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=ppo", "env=gym", "env.make=user_envs:ColourAndFlip", "env.max_episode_steps=10",
                   "total_frames=16384", "seed=3", "logger=none", "eval.video=false", f"hydra.run.dir={run_dir}")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["eval_return_mean"] >= 9.5, summary
    agent = deeprl.load(run_dir, trust_run_code=True)
    mean, _ = deeprl.evaluate_policy(agent, user_envs.ColourAndFlip(), episodes=20, seed=0)
    assert mean >= 9.5


@pytest.mark.slow
def test_a_sweep_composes_the_tuned_config_of_its_id_and_the_network_of_its_space_as_a_single_run_does(tmp_path):
    """A sweep's points are composed again by Hydra's app, from the command line: the choices a single
    run's composition makes for env=gym (its id's tuned config, a Dict image's network) are given to it."""
    from omegaconf import OmegaConf

    sweeps = {"tuned": ["algo=dqn", "env=gym", "env.id=Acrobot-v1", "total_frames=1088", "algo.warmup_frames=1024"],
              "network": ["algo=ppo", "env=gym", "env.make=user_envs:ColourAndFlip", "env.max_episode_steps=10",
                          "total_frames=256", "algo.frames_per_batch=64", "algo.minibatch_size=32"]}
    for name, keys in sweeps.items():
        proc = run_cli("deeprl.train", "-m", *keys, "seed=0,1", "eval.episodes=2", "logger=none", "eval.video=false",
                       f"hydra.sweep.dir={tmp_path / name}")
        assert proc.returncode == 0, proc.stderr
        for point in ("0", "1"):
            cfg = OmegaConf.load(tmp_path / name / point / "config.yaml")
            if name == "tuned":  # configs/tuned/dqn-Acrobot-v1.yaml's, under the command line's
                assert (cfg.algo.lr, cfg.algo.target_update, cfg.algo.warmup_frames) == (0.00063, "hard", 1024)
            else:
                assert cfg.network._target_ == "deeprl.nets.ImageAndVector" and list(cfg.network.image_shape) == [6, 6, 3]
