"""Continuous control: the torch Pendulum against Gymnasium's, the squashed Gaussian's log-probability,
TD3's target smoothing, SAC's temperature, SAC's resume, smoke runs through the CLI and the one-line
refusals of actions an algorithm cannot take."""

import math

import gymnasium as gym
import numpy as np
import pytest
import torch
from conftest import TINY, read_summary, run_cli, scalars, tiny_with
from torch import nn
from torchrl.envs import ClipTransform
from torchrl.modules import IndependentNormal

from deeprl.config import ConfigError
from deeprl.envs import make_env
from deeprl.envs.pendulum import PendulumEnv
from deeprl.train import resolve_config

# A budget that runs every part of an off-policy continuous run (warm-up, updates, eval, checkpoint).
TINY_CONTINUOUS = ["env=pendulum",
                   *tiny_with("algo.updates_per_batch=4", base=[o for o in TINY if not o.startswith("algo.eps_anneal")])]


@pytest.mark.slow
def test_pendulum_steps_as_gymnasiums_from_the_same_states_and_actions():
    rng = np.random.default_rng(0)
    reference = gym.make("Pendulum-v1").unwrapped
    reference.reset(seed=0)
    n = 256
    # states past the speed limit and torques past the bounds: both clipping rules are exercised
    states = np.stack([rng.uniform(-2 * math.pi, 2 * math.pi, n), rng.uniform(-10, 10, n)], -1)
    torques = rng.uniform(-3, 3, n).astype(np.float32)
    env = PendulumEnv(n)
    td = env.reset()
    env.state = torch.as_tensor(states, dtype=torch.float64)  # the same states as the reference's
    td = env.step(td.set("action", torch.as_tensor(torques).reshape(n, 1)))
    for i in range(n):
        reference.state = states[i].copy()
        obs, reward, terminated, truncated, _ = reference.step(np.array([torques[i]]))
        torch.testing.assert_close(td["next", "observation"][i], torch.as_tensor(obs), atol=1e-5, rtol=1e-5)
        assert td["next", "reward"][i].item() == pytest.approx(float(reward), abs=1e-4)
        assert not terminated and not td["next", "terminated"][i].item()


def test_pendulum_truncates_at_200_steps_like_gymnasiums():
    ours, theirs = make_env("pendulum", 2, seed=0), make_env("pendulum_gym", 2, seed=0)
    for env in (ours, theirs):
        rollout = env.rollout(200, break_when_any_done=False)
        truncated = rollout["next", "truncated"].squeeze(-1)
        assert truncated[:, :199].sum() == 0 and truncated[:, 199].all()
        assert not rollout["next", "terminated"].any()


def test_the_squashed_gaussian_log_prob_has_the_tanh_correction():
    from deeprl.nets.continuous import make_tanh_normal_actor

    cfg = resolve_config(["algo=sac", "env=pendulum"])
    env = make_env("pendulum", 4, seed=0)
    actor = make_tanh_normal_actor(cfg, env)
    td = env.reset()
    dist = actor.get_dist(actor[0](td.clone()))
    loc, scale = actor[0](td.clone())["loc"], actor[0](td.clone())["scale"]
    x = torch.tensor([[-1.5], [-0.2], [0.3], [1.1]])
    action = 2.0 * torch.tanh(x)  # bounds [-2, 2]
    by_hand = torch.distributions.Normal(loc, scale).log_prob(x) - torch.log(2.0 * (1 - torch.tanh(x) ** 2))
    torch.testing.assert_close(dist.log_prob(action), by_hand.sum(-1), atol=1e-4, rtol=1e-4)


class ZeroActor(nn.Module):
    """mu(s) = 0 for every state (tanh(0) is the middle of the bounds)."""

    def __init__(self, obs_shape, num_outputs):
        super().__init__()
        self.bias = nn.Parameter(torch.zeros(num_outputs))

    def forward(self, obs):
        return obs[:, :1] * 0 + self.bias


class ActionAsValue(nn.Module):
    """Q(s, a) = a: the target value shows the smoothed target action itself."""

    def __init__(self, obs_shape, action_dim, num_outputs=1):
        super().__init__()
        self.weight = nn.Parameter(torch.ones(()))

    def forward(self, observation, action):
        return action * self.weight


def _batch(env, frames=512):
    return env.rollout(frames // env.batch_size[0], break_when_any_done=False).reshape(-1)


def test_td3_target_smoothing_noise_stays_within_its_clip():
    from deeprl.algos.td3 import TD3

    cfg = resolve_config(["algo=td3", "env=pendulum", "algo.policy_noise=10.0", "algo.noise_clip=0.1"])
    env = make_env("pendulum", 8, seed=0)
    agent = TD3(cfg, env, network={"actor": ZeroActor, "critic": ActionAsValue})
    smoothed = agent.smoothed_next_value(_batch(env))  # min over the twins of Q(s', mu'(s') + noise) = the noise
    clip = 0.1 * 2.0  # noise_clip in units of the half-range (2 N m)
    assert smoothed.abs().max() <= clip + 1e-6
    assert smoothed.abs().max() > 0.9 * clip  # a noise std of 10 half-ranges reaches the clip


@pytest.mark.parametrize("exploration", ["gaussian", "ornstein_uhlenbeck"])
def test_td3_explores_with_noise_correlated_in_time_when_asked_restarting_at_each_episode(exploration):
    from deeprl.algos.td3 import TD3
    from deeprl.loops import make_collector

    cfg = resolve_config(["algo=td3", "env=pendulum", "env.num_envs=4", f"algo.exploration={exploration}",
                          "algo.exploration_noise=0.3", "algo.frames_per_batch=1200"])
    env = TD3.make_train_env(cfg)
    agent = TD3(cfg, env, network={"actor": ZeroActor, "critic": ActionAsValue})
    batch = next(iter(make_collector(cfg, env, agent.behaviour_policy(), 1200)))  # [4 copies, 300 steps]
    noise = batch["action"].squeeze(-1)  # mu(s) = 0: the action is the noise (sigma 0.6 N m, rarely at the bounds)
    within = noise[:, 1:200], noise[:, :199]  # consecutive steps of each copy's first episode (Pendulum: 200 steps)
    lag_one = torch.corrcoef(torch.stack([within[0].reshape(-1), within[1].reshape(-1)]))[0, 1]
    step = batch["step_count"].squeeze(-1)
    if exploration == "gaussian":
        assert lag_one.abs() < 0.2  # independent draws
        return
    assert "is_init" not in agent.replayable(batch).keys()  # the process's state is not a transition's
    assert lag_one > 0.95  # each step moves the last one's noise by sigma sqrt(dt) = 0.06
    first, late = noise[step == 0], noise[step == 199]  # step_count 0: an episode's first step, where is_init zeroes it
    assert first.numel() == 8 and first.abs().max() < 4 * 0.6 * 0.1  # one step of the process from 0
    assert late.abs().mean() > 0.25  # ~0.7 after 200 steps


@pytest.mark.parametrize("target_entropy, direction", [(5.0, 1), (-20.0, -1)])
def test_sac_temperature_moves_toward_the_target_entropy(target_entropy, direction):
    from deeprl.algos.sac import SAC

    cfg = resolve_config(["algo=sac", "env=pendulum", f"algo.target_entropy={target_entropy}", "algo.alpha_lr=0.01"])
    env = make_env("pendulum", 8, seed=0)
    agent = SAC(cfg, env)
    batch = _batch(env, 256)
    alphas = [float(agent.update(batch)["train/alpha"]) for _ in range(20)]
    # below the target entropy alpha grows (more entropy pays), above it alpha shrinks
    assert (alphas[-1] - alphas[0]) * direction > 0, alphas


@pytest.mark.parametrize("algo", ["sac", "td3", "dqn"])
def test_lr_end_decays_every_step_size_in_proportion_and_resumes_from_the_optimizer_state(algo):
    from deeprl.algos import algorithms

    env_name = "cartpole" if algo == "dqn" else "pendulum"
    cfg = resolve_config([f"algo={algo}", f"env={env_name}", "algo.lr=0.0008", "algo.lr_end=0.0002",
                          *(["algo.alpha_lr=0.004"] if algo == "sac" else [])])
    cls = algorithms()[algo]
    agent = cls(cfg, make_env(env_name, 2, seed=0))
    optimizers = [c for c in agent.checkpoint_components().values() if isinstance(c, torch.optim.Optimizer)]
    starts = [group["lr"] for o in optimizers for group in o.param_groups]
    assert sorted(set(starts)) == ([0.0008, 0.004] if algo == "sac" else [0.0008])
    agent.set_progress(0.5)  # lr: 0.0008 -> 0.0002 is a factor of 1/4 at the end, 5/8 halfway
    assert [group["lr"] for o in optimizers for group in o.param_groups] == pytest.approx([s * 0.625 for s in starts])
    resumed = cls(cfg, make_env(env_name, 2, seed=0))  # a resumed run: the optimizers' state, then the schedule
    again = [c for c in resumed.checkpoint_components().values() if isinstance(c, torch.optim.Optimizer)]
    for mine, saved in zip(again, optimizers):
        mine.load_state_dict(saved.state_dict())  # the halfway step sizes
    resumed.set_progress(1.0)
    assert [group["lr"] for o in again for group in o.param_groups] == pytest.approx([s * 0.25 for s in starts])


@pytest.mark.slow
def test_a_sac_run_resumes_with_its_buffer_targets_and_temperature(tmp_path):
    from torchrl.checkpoint import Checkpoint
    from torchrl.data import LazyTensorStorage, ReplayBuffer

    from deeprl.algos.sac import SAC
    from deeprl.run.replay_storage import save_filled_part_only

    run_dir = tmp_path / "run"
    first = run_cli("deeprl.train", "algo=sac", f"hydra.run.dir={run_dir}", *TINY_CONTINUOUS)
    assert first.returncode == 0, first.stderr
    cfg = resolve_config(["algo=sac", *TINY_CONTINUOUS])
    env = make_env("pendulum", 2, seed=0)
    fresh, loaded = SAC(cfg, env), SAC(cfg, env)
    replay_buffer = ReplayBuffer(storage=LazyTensorStorage(cfg.algo.buffer_size))
    save_filled_part_only(replay_buffer.storage)
    saved = {**loaded.checkpoint_components(), "replay_buffer": replay_buffer}
    Checkpoint(**saved).load(max((run_dir / "checkpoints").glob("checkpoint-*")), components=set(saved))
    assert len(replay_buffer) == 512  # every transition of the run
    assert loaded.log_alpha.item() != fresh.log_alpha.item()  # alpha moved and came back
    ours, theirs = (torch.stack([torch.cat([p.flatten() for p in c.parameters()]) for c in a.target_critics])
                    for a in (loaded, fresh))
    assert ours.shape[0] == 2  # both target critics
    assert all(not torch.equal(ours[k], theirs[k]) for k in range(2))
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    assert f"resumed {run_dir} at 512 frames" in resumed.stdout
    summary = read_summary(run_dir)
    # 4 updates in each 64-frame batch from the warm-up's end (128 frames) on: batches 2 to 12
    assert summary["frames"] == 768 and summary["updates"] == 4 * 11
    assert [step for step, _ in scalars(run_dir)["train/alpha"]][-1] == 768


@pytest.mark.slow
@pytest.mark.parametrize("algo, tags", [
    ("sac", {"loss/actor", "loss/qvalue", "loss/alpha", "train/alpha", "train/entropy"}),
    ("td3", {"loss/actor", "loss/qvalue"}),
])
def test_a_continuous_algorithm_trains_through_the_cli(algo, tags, tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"algo={algo}", f"hydra.run.dir={run_dir}", *TINY_CONTINUOUS)
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert (summary["algo"], summary["env"], summary["frames"]) == (algo, "pendulum", 512)
    assert -2000 < summary["eval_return_mean"] <= 0
    assert tags | {"eval/episode_return", "train/episode_return"} <= set(scalars(run_dir))
    evaluated = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert evaluated.returncode == 0, evaluated.stderr


@pytest.mark.parametrize("args, line", [
    (["algo=dqn", "env=pendulum"], "env: dqn needs discrete actions; pendulum's are continuous: use a2c, gail, ppo, "
                                   "recurrent_ppo, reinforce, sac, td3"),
    (["algo=sac", "env=cartpole"], "env: sac needs continuous actions; cartpole's are discrete: use a2c, behaviour_cloning, "
                                   "dagger, dqn, gail, hill_climbing, ppo, pqn, rainbow, recurrent_ppo, reinforce, rlhf"),
    (["algo=td3", "env=breakout"], "env: td3 needs continuous actions; breakout's are discrete: use a2c, behaviour_cloning, "
                                   "dagger, dqn, gail, hill_climbing, ppo, pqn, rainbow, recurrent_ppo, reinforce, rlhf"),
    (["algo=td3", "env=pendulum", "env.max_torque=-1"], "env.max_torque: expected a number > 0, got -1"),
    # an id of another family is refused by name, before its actions: it would train with MuJoCo's 1,000-step limit
    (["algo=sac", "env=mujoco", "env.id=Acrobot-v1"], "env.id: expected a Gymnasium MuJoCo id such as HalfCheetah-v5, got "
                                                      "'Acrobot-v1', a classic_control task: no deeprl env group runs "
                                                      "classic_control's tasks yet"),
    (["algo=dqn", "env=mujoco", "env.id=CartPole-v1"], "env.id: expected a Gymnasium MuJoCo id such as HalfCheetah-v5, got "
                                                       "'CartPole-v1', a classic_control task: env=cartpole_gym runs it "
                                                       "(env=cartpole: the same task in torch)"),
])
def test_actions_an_algorithm_cannot_take_are_refused_in_one_line(args, line, tmp_path):
    proc = run_cli("deeprl.train", *args, f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 2
    assert proc.stderr == f"deeprl: error: {line}\n"
    assert not (tmp_path / "run").exists()


def test_the_custom_sac_critic_example_trains(tmp_path):
    import deeprl
    from examples.custom_sac_critic import LayerNormCritic

    summary = deeprl.learn("sac", "pendulum", network={"critic": LayerNormCritic}, run_dir=tmp_path / "run",
                           overrides=[o for o in TINY_CONTINUOUS if not o.startswith("env=")])
    assert summary["frames"] == 512 and summary["updates"] == 4 * 7
    assert "LayerNormCritic" in (tmp_path / "run" / "config.yaml").read_text()


def test_a_critic_of_the_wrong_shape_is_refused_in_one_line(tmp_path):
    import deeprl
    from deeprl.config import ConfigError

    class Wrong(nn.Module):
        def __init__(self, obs_shape, action_dim, num_outputs=1):
            super().__init__()
            self.linear = nn.Linear(obs_shape[0] + action_dim, 3)

        def forward(self, observation, action):
            return self.linear(torch.cat([observation, action], -1))

    with pytest.raises(ConfigError, match=r"^network: critic output shape: expected \[2, 1\] \(batch, 1 output\) for "
                                          r"observations \[2, 3\] and actions \[2, 1\], got \[2, 3\]$"):
        deeprl.learn("sac", "pendulum", network={"critic": Wrong}, run_dir=tmp_path / "run")
    assert not (tmp_path / "run").exists()


# ---- Gaussian policies in the policy-gradient family -------------------------------------------

TINY_PG = ["env=pendulum", "total_frames=512", "env.num_envs=2", "env.max_episode_steps=32", "algo.frames_per_batch=128",
           "eval.episodes=2", "eval.interval_frames=256", "checkpoint.interval_frames=256"]


@pytest.mark.slow
@pytest.mark.parametrize("algo, distribution, log_std", [
    ("ppo", "auto", "state_independent"),
    ("a2c", "normal", "state_dependent"),
    ("reinforce", "tanh_normal", "state_dependent"),
])
def test_a_policy_gradient_algorithm_trains_on_continuous_actions_through_the_cli(algo, distribution, log_std, tmp_path):
    run_dir = tmp_path / "run"
    extra = ["algo.minibatch_size=64"] if algo == "ppo" else []
    proc = run_cli("deeprl.train", f"algo={algo}", f"algo.distribution={distribution}", f"algo.log_std={log_std}",
                   f"hydra.run.dir={run_dir}", *TINY_PG, *extra)
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert (summary["algo"], summary["env"], summary["frames"]) == (algo, "pendulum", 512)
    assert summary["updates"] > 0
    assert -500 < summary["eval_return_mean"] <= 0  # 32 steps of at most -16.3 each
    assert {"loss/policy", "eval/episode_return"} <= set(scalars(run_dir))
    evaluated = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert evaluated.returncode == 0, evaluated.stderr


def _pg_agent(*overrides, network=None):
    from deeprl.algos.ppo import PPO

    cfg = resolve_config(["algo=ppo", "env=pendulum", "env.num_envs=4", *overrides])
    env, _ = PPO.make_envs(cfg)
    return PPO(cfg, env, network), env


def test_the_state_independent_tanh_normal_policy_scores_actions_by_hand():
    agent, env = _pg_agent()
    scale_module = agent.actor[0].module[-1]  # AddStateIndependentNormalScale
    with torch.no_grad():
        scale_module.state_independent_scale.fill_(math.log(0.5))  # log std: std 0.5
    td = agent.actor[0](env.reset())
    torch.testing.assert_close(td["scale"], torch.full((4, 1), 0.5))
    x = torch.tensor([[-1.5], [-0.2], [0.3], [1.1]])  # pre-tanh samples; bounds [-2, 2]
    by_hand = torch.distributions.Normal(td["loc"], 0.5).log_prob(x) - torch.log(2.0 * (1 - torch.tanh(x) ** 2))
    torch.testing.assert_close(agent.actor.get_dist(td).log_prob(2.0 * torch.tanh(x)), by_hand.sum(-1),
                               atol=1e-4, rtol=1e-4)


def test_gsde_scores_its_state_dependent_std_by_hand():
    agent, env = _pg_agent("algo.log_std=gsde", "algo.log_std_init=-1.0", "network.hidden_sizes=[8,3]")
    head = agent.actor[0].module[-1]  # StateDependentNoise: the MLP's last layer and the matrix of log stds
    assert head.log_std.shape == (3, 1) and torch.all(head.log_std == -1.0)
    with torch.no_grad():
        head.log_std.copy_(torch.tensor([[-1.0], [0.0], [0.5]]))
    td = agent.actor[0](env.reset())
    phi = td["gsde_features"]  # the last hidden layer's activations
    assert phi.shape == (4, 3)
    by_hand = (phi[:, :1] ** 2 * math.exp(-1.0) ** 2 + phi[:, 1:2] ** 2 + phi[:, 2:] ** 2 * math.exp(0.5) ** 2 + 1e-6).sqrt()
    torch.testing.assert_close(td["scale"], by_hand)
    torch.testing.assert_close(td["loc"], head.head(phi))  # the mean: the network's own last layer on phi
    assert agent.actor[-1].distribution_class is IndependentNormal  # auto with gsde: SB3's unsquashed Gaussian,
    assert any(isinstance(t, ClipTransform) for t in env.transform)  # its samples clipped on their way to the env


def test_gsde_explores_with_one_noise_matrix_per_copy_and_rollout():
    from deeprl.loops import make_collector

    agent, env = _pg_agent("algo.log_std=gsde", "algo.log_std_init=-0.5", "network.hidden_sizes=[8,3]",
                           "network.activation=tanh", "algo.frames_per_batch=64", "algo.minibatch_size=64")
    collector = make_collector(agent.cfg, env, agent.collection_policy(), 128)  # 4 copies x 16 steps; phi: 3 features
    batches = iter(collector)
    first = next(batches).clone()
    agent.set_progress(0.5)  # what the loop calls between two rollouts
    second = next(batches).clone()
    collector.shutdown()

    def fit(batches, copy):  # least squares E of (action - mu) = phi E over the steps of one copy
        phi = torch.cat([b["gsde_features"][copy] for b in batches])
        noise = torch.cat([(b["action"] - b["loc"])[copy] for b in batches])
        matrix = torch.linalg.lstsq(phi, noise).solution
        return matrix, (phi @ matrix - noise).abs().max()

    matrices = []
    for copy in range(4):
        matrix, residual = fit([first], copy)
        assert residual < 1e-5  # 16 steps, 3 features: one matrix gives every step's noise
        matrices.append(matrix)
        assert fit([first, second], copy)[1] > 1e-2  # a new matrix for the next rollout
    assert not torch.allclose(matrices[0], matrices[1])  # each copy its own
    # the behaviour log-probability is the Gaussian's of sigma(s), the one the loss scores
    torch.testing.assert_close(first["action_log_prob"], agent.actor.get_dist(first).log_prob(first["action"]))


class Tanh3(nn.Module):
    def __init__(self, obs_shape, num_outputs):
        super().__init__()
        self.linear = nn.Linear(obs_shape[0], num_outputs)

    def forward(self, obs):
        return self.linear(obs)


def test_gsde_on_a_network_whose_features_it_cannot_find_is_refused():
    with pytest.raises(ConfigError, match=r"^algo.log_std: gsde reads the policy network's last hidden features; expected "
                                          r"deeprl's MLP or an nn.Sequential ending in nn.Linear, got Tanh3$"):
        _pg_agent("algo.log_std=gsde", network={"actor": Tanh3, "critic": Tanh3})


class FarMean(nn.Module):
    """A mean of 10 N m for every state, far past the bounds of [-2, 2] (and log std 0 if asked)."""

    def __init__(self, obs_shape, num_outputs):
        super().__init__()
        self.num_outputs = num_outputs
        self.bias = nn.Parameter(torch.tensor([10.0, 0.0][:num_outputs]))

    def forward(self, obs):
        return obs[:, :1] * 0 + self.bias


def test_normal_samples_reach_the_env_clipped_and_the_loss_scores_them_unclipped():
    from deeprl.envs import make_env

    agent, env = _pg_agent("algo.distribution=normal", network={"actor": FarMean, "critic": FarMean})
    rollout = env.rollout(5, agent.actor, break_when_any_done=False)
    raw = rollout["action"]
    assert (raw > 2.0).any()  # the collected batch keeps the unclipped sample...
    log_prob = agent.actor.get_dist(agent.actor[0](rollout.select("observation").clone())).log_prob(raw)
    torch.testing.assert_close(log_prob, rollout["action_log_prob"])  # ...and its log-probability
    plain = make_env("pendulum", 4, seed=0)  # the same env without the clip, fed clipped actions
    td = plain.reset()
    for t in range(5):
        td["action"] = raw[:, t].clamp(-2.0, 2.0)
        td = plain.step(td)
        torch.testing.assert_close(td["next", "observation"], rollout["next", "observation"][:, t])
        td = td["next"].exclude("reward", "done", "terminated", "truncated")


@pytest.mark.parametrize("distribution, expected", [("normal", 2.0), ("tanh_normal", 2.0 * math.tanh(10.0))])
def test_the_greedy_action_of_a_gaussian_policy_lies_inside_the_bounds(distribution, expected):
    from torchrl.envs import ExplorationType, set_exploration_type

    agent, env = _pg_agent(f"algo.distribution={distribution}", network={"actor": FarMean, "critic": FarMean})
    greedy = agent.eval_policy()(env.reset())["action"]
    torch.testing.assert_close(greedy, torch.full((4, 1), expected))
    if distribution == "tanh_normal":  # what TorchRL's actor returns in deterministic mode
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            torch.testing.assert_close(agent.actor(env.reset())["action"], greedy)


@pytest.mark.parametrize("args, line", [
    (["algo=ppo", "env=pendulum", "algo.distribution=categorical"],
     "algo.distribution: 'categorical' needs discrete actions; pendulum's are continuous: use auto, tanh_normal or normal"),
    (["algo=a2c", "env=cartpole", "algo.distribution=tanh_normal"],
     "algo.distribution: 'tanh_normal' needs continuous actions; cartpole's are discrete: use auto, categorical or "
     "one_hot_categorical"),
    (["algo=ppo", "env=pendulum", "algo.log_std=learned"],
     "algo.log_std: expected one of state_independent, state_dependent, gsde, got 'learned' (str)"),
    (["algo=ppo", "env=pendulum", "algo.log_std=gsde", "algo.distribution=tanh_normal"],
     "algo.distribution: log_std=gsde explores around an unsquashed Gaussian: expected auto or normal, got 'tanh_normal'"),
    (["algo=ppo", "env=pendulum", "algo.log_std=gsde", "collector.workers=2"],
     "collector.workers: log_std=gsde redraws its noise in the training process: expected 1 with the local backend, "
     "got 2 (local)"),
    (["algo=recurrent_ppo", "env=pendulum", "algo.log_std=gsde"],
     "algo.log_std: gsde's noise matrix is drawn on a feed-forward policy's features; expected state_independent or "
     "state_dependent with algo=recurrent_ppo, got 'gsde'"),
])
def test_a_distribution_that_does_not_fit_the_actions_is_refused_in_one_line(args, line, tmp_path):
    proc = run_cli("deeprl.train", *args, f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 2
    assert proc.stderr == f"deeprl: error: {line}\n"
    assert not (tmp_path / "run").exists()


def test_a_gaussian_actor_network_of_the_wrong_shape_or_with_nan_actions_is_refused():
    from deeprl.config import ConfigError

    class NaNMean(FarMean):
        def forward(self, obs):
            return super().forward(obs) * float("nan")

    # state_dependent wants mean and log std: 2 outputs for Pendulum's one torque
    with pytest.raises(ConfigError, match=r"actor network.*2"):
        _pg_agent("algo.log_std=state_dependent", network={"actor": lambda obs_shape, num_outputs: FarMean(obs_shape, 1)})
    with pytest.raises(ConfigError, match=r"^network: the actor network's actions are not finite"):
        _pg_agent(network={"actor": NaNMean})
