"""The policy-gradient family (REINFORCE, A2C, PPO): smoke runs through the CLI, the advantage
estimators' handling of termination vs truncation, REINFORCE's complete-episode mask, custom
actor/critic networks, seeded determinism, resume, the course view and bad values."""

import pytest
import torch
from conftest import read_summary, run_cli, scalars
from tensordict import TensorDict
from torch import nn

import deeprl
from deeprl.algos.reinforce import complete_episodes
from deeprl.envs import make_env
from deeprl.nets.actor_critic import greedy_policy, make_actor_critic
from deeprl.train import resolve_config
from examples.custom_actor_critic import LayerNormMLP, WideCritic

PG_TINY = [
    "total_frames=512",
    "env.num_envs=4",
    "algo.frames_per_batch=128",
    "eval.episodes=2",
    "eval.interval_frames=256",
    "checkpoint.interval_frames=256",
    "eval.stop_on_solve=false",
]
PPO_TINY = [*PG_TINY, "algo.minibatch_size=64", "algo.epochs=2"]
TINY_FOR = {"ppo": PPO_TINY, "a2c": PG_TINY, "reinforce": PG_TINY}
TAGS = {
    "ppo": ["loss/policy", "loss/value", "loss/entropy", "train/approx_kl", "train/clip_fraction"],
    "a2c": ["loss/policy", "loss/value", "loss/entropy"],
    "reinforce": ["loss/policy", "loss/value"],
}
SPINE_TAGS = ["train/explained_variance", "train/grad_norm", "train/episode_return", "train/episode_length",
              "train/fps", "eval/episode_return"]


def _learn(tmp_path, algo, name, *overrides, network=None, env="cartpole"):
    return deeprl.learn(algo, env, overrides=[*TINY_FOR[algo], "progress=off", *overrides],
                        run_dir=tmp_path / name, network=network)


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "a2c", "reinforce"])
def test_smoke_through_the_cli_logs_the_family_tags(tmp_path, algo):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"algo={algo}", f"hydra.run.dir={run_dir}", *TINY_FOR[algo], "progress=lines")
    assert proc.returncode == 0, proc.stderr
    summary = read_summary(run_dir)
    assert summary["frames"] == 512 and summary["updates"] > 0 and summary["eval_episodes"] == 2
    curves = scalars(run_dir)
    for tag in TAGS[algo] + SPINE_TAGS:
        assert tag in curves, tag
        assert all(v == v for _, v in curves[tag]), f"{tag} has NaN"  # noqa: PLR0124
    assert (run_dir / "config.yaml").exists() and any((run_dir / "checkpoints").iterdir())
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert proc.returncode == 0, proc.stderr


class _FirstFeature(nn.Module):
    """V(s) = s[0]: a critic whose values we can read off the observation."""

    def forward(self, obs):
        return obs[..., :1]


def advantage_estimator(cfg, critic, kind: str):
    """The on-policy family's advantages (``OnPolicyAlgorithm.advantages``) with ``critic`` as V and
    ``kind`` gae, or nstep (the discounted returns)."""
    from deeprl.algos.a2c import A2C

    agent = A2C(cfg, make_env("cartpole"))
    agent.critic, agent.advantage = critic, "gae" if kind == "gae" else "returns"
    return agent.advantages


@pytest.mark.parametrize("kind", ["gae", "nstep"])
def test_advantage_bootstraps_through_truncation_not_termination(kind):
    """One step s -> s' with reward 1, V(s) = 0, V(s') = 5: the advantage is 1 when s' ends the
    episode by termination, and 1 + gamma * 5 when a time limit truncates it (or the rollout ends)."""
    from torchrl.modules import ValueOperator

    cfg = resolve_config(["algo=a2c", "algo.gamma=0.9", "algo.gae_lambda=0.95"])
    estimator = advantage_estimator(cfg, ValueOperator(_FirstFeature(), in_keys=["observation"]), kind)

    def advantage(terminated: bool, truncated: bool) -> float:
        flag = lambda v: torch.tensor([[[v]]])  # noqa: E731  [envs=1, time=1, 1]
        td = TensorDict(
            {
                "observation": torch.zeros(1, 1, 4),
                "next": {
                    "observation": torch.tensor([[[5.0, 0, 0, 0]]]),
                    "reward": torch.tensor([[[1.0]]]),
                    "terminated": flag(terminated),
                    "truncated": flag(truncated),
                    "done": flag(terminated or truncated),
                },
            },
            batch_size=[1, 1],
        )
        estimator(td)
        assert td["value_target"].item() == pytest.approx(td["advantage"].item())  # V(s) = 0
        return td["advantage"].item()

    assert advantage(terminated=True, truncated=False) == pytest.approx(1.0)
    assert advantage(terminated=False, truncated=True) == pytest.approx(1.0 + 0.9 * 5.0)
    assert advantage(terminated=False, truncated=False) == pytest.approx(1.0 + 0.9 * 5.0)


def test_nstep_returns_stop_at_episode_boundaries():
    """TD(1) over a rollout with an episode ending by termination at t=1: G_0 = 1 + 0.5 * 1, G_1 = 1,
    and the new episode's last step bootstraps from V at the rollout's end (V(s) = s[0] = 4)."""
    from torchrl.modules import ValueOperator

    cfg = resolve_config(["algo=a2c", "algo.gamma=0.5"])
    estimator = advantage_estimator(cfg, ValueOperator(_FirstFeature(), in_keys=["observation"]), "nstep")
    terminated = torch.tensor([False, True, False]).reshape(1, 3, 1)
    next_obs = torch.zeros(1, 3, 4)
    next_obs[0, 2, 0] = 4.0
    td = TensorDict(
        {
            "observation": torch.zeros(1, 3, 4),
            "next": {"observation": next_obs, "reward": torch.ones(1, 3, 1), "terminated": terminated,
                     "truncated": torch.zeros_like(terminated), "done": terminated.clone()},
        },
        batch_size=[1, 3],
    )
    estimator(td)
    assert td["value_target"].squeeze().tolist() == pytest.approx([1.5, 1.0, 1.0 + 0.5 * 4.0])


def test_reinforce_keeps_only_steps_of_episodes_that_ended_in_the_batch():
    done = torch.tensor([[False, True, False, False], [False, False, False, True], [False, False, False, False]])
    td = TensorDict({"next": {"done": done.unsqueeze(-1)}}, batch_size=[3, 4])
    assert complete_episodes(td).tolist() == [
        [True, True, False, False],  # the second episode is unfinished when the batch ends
        [True, True, True, True],
        [False, False, False, False],
    ]


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "a2c", "reinforce"])
def test_same_seed_gives_identical_curves(tmp_path, algo):
    a, b, c = (_learn(tmp_path, algo, n, f"seed={s}") for n, s in (("a", 3), ("b", 3), ("c", 4)))
    sa, sb, sc = (scalars(tmp_path / n) for n in "abc")
    for tag in ("loss/policy", "loss/value", "train/episode_return", "eval/episode_return"):
        assert sa[tag] == sb[tag], tag
    assert a["eval_returns"] == b["eval_returns"]
    assert sa["loss/policy"] != sc["loss/policy"]


def test_ppo_resume_continues_frames_and_curve(tmp_path):
    first = _learn(tmp_path, "ppo", "run")
    lr_before = scalars(tmp_path / "run")["train/lr"][-1][1]
    resumed = deeprl.learn("ppo", overrides=[*PPO_TINY, "progress=off", f"resume={tmp_path / 'run'}", "total_frames=1024"])
    assert resumed["frames"] == 1024 and first["frames"] == 512
    curve = scalars(tmp_path / "run")
    steps = sorted(s for s, _ in curve["loss/policy"])
    assert len(steps) == len(set(steps)), "the resumed curve must continue, not restart at 0"
    assert steps[0] <= 512 < steps[-1] == 1024
    # the learning rate's annealing follows the new budget, from where the run stopped
    # (the first resumed batch ends at 640 of 1024 frames: lr * (1 - 640/1024))
    lr = resolve_config(["algo=ppo", *PPO_TINY]).algo.lr
    lr_after = [v for s, v in sorted(curve["train/lr"]) if s > 512]
    assert lr_before == 0.0 and lr_after[0] == pytest.approx(lr * (1 - 640 / 1024)) and lr_after[-1] == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("algo", ["ppo", "a2c"])
def test_custom_actor_and_critic_plug_in(tmp_path, algo):
    summary = _learn(tmp_path, algo, "two", network={"actor": LayerNormMLP, "critic": WideCritic})
    assert summary["frames"] == 512
    actor, critic = make_actor_critic(resolve_config([f"algo={algo}"]), make_env("cartpole"),
                                      {"actor": LayerNormMLP, "critic": WideCritic})
    assert any(isinstance(m, nn.LayerNorm) for m in actor.modules())
    assert any(isinstance(m, WideCritic) for m in critic.modules())
    returns = deeprl.evaluate_run(tmp_path / "two", episodes=2, network={"actor": LayerNormMLP, "critic": WideCritic})
    assert returns.shape == (2,)


def test_shared_torso_is_one_module_under_both_heads(tmp_path):
    cfg = resolve_config(["algo=a2c", "algo.shared_torso=true", "algo.torso_features=32"])
    actor, critic = make_actor_critic(cfg, make_env("cartpole"), LayerNormMLP)
    actor_torso = next(m for m in actor.modules() if isinstance(m, LayerNormMLP))
    critic_torso = next(m for m in critic.modules() if isinstance(m, LayerNormMLP))
    assert actor_torso is critic_torso and actor_torso.out.out_features == 32
    summary = _learn(tmp_path, "a2c", "shared", "algo.shared_torso=true",
                     "network._target_=examples.custom_actor_critic.LayerNormMLP")
    assert summary["frames"] == 512


@pytest.mark.parametrize("network", ["mlp", "minatar_cnn"])
def test_orthogonal_init_starts_from_a_near_uniform_policy(network):
    env_name = "cartpole" if network == "mlp" else "catch"
    cfg = resolve_config(["algo=ppo", f"env={env_name}", f"network={network}", "algo.init=orthogonal"])
    env = make_env(env_name)
    actor, critic = make_actor_critic(cfg, env)
    layers = lambda m: [x for x in m.modules() if isinstance(x, (nn.Linear, nn.Conv2d))]  # noqa: E731
    for module, gain in ((actor, 0.01), (critic, 1.0)):
        *hidden, out = layers(module)
        for layer in (*hidden, out):
            assert torch.count_nonzero(layer.bias) == 0
        w = out.weight  # orthogonal rows (fewer rows than columns) scaled by the gain
        assert torch.allclose(w @ w.T, gain**2 * torch.eye(w.shape[0]), atol=1e-5)
        w = hidden[0].weight.flatten(1)
        assert torch.allclose(w @ w.T if w.shape[0] <= w.shape[1] else w.T @ w,
                              2 * torch.eye(min(w.shape)), atol=1e-4)
    logits = actor(env.reset())["logits"]
    assert (logits.softmax(-1) - 1 / logits.shape[-1]).abs().max() < 0.05
    default = make_actor_critic(resolve_config(["algo=ppo"]), make_env("cartpole"))[0]
    assert layers(default)[-1].bias.abs().sum() > 0  # algo.init=torch keeps the layers' own init


@pytest.mark.parametrize("env_name, distribution", [("cartpole", "auto"), ("gridworld", "auto"), ("catch", "categorical")])
def test_greedy_policy_takes_the_actors_deterministic_action(env_name, distribution):
    from torchrl.envs import ExplorationType, set_exploration_type

    cfg = resolve_config(["algo=ppo", f"env={env_name}", f"algo.distribution={distribution}"])
    env = make_env(env_name, num_envs=64, seed=0)
    actor, _ = make_actor_critic(cfg, env)
    greedy = greedy_policy(actor, env.action_spec_unbatched)
    td = env.reset()
    torch.manual_seed(0)
    with torch.no_grad():  # large random weights: different states get different most-probable actions
        for p in actor.parameters():
            p.normal_(0, 1)
    # and far-apart states: random cart-pole states, random bits on the grid
    td["observation"] = torch.randn(64, 4) * 3 if env_name == "cartpole" else env.observation_spec["observation"].rand()
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        expected = actor(td.clone())["action"]
    got = greedy(td.clone())["action"]
    assert got.dtype == expected.dtype and torch.equal(got, expected)
    assert len(torch.unique(got.reshape(64, -1), dim=0)) > 1  # not one action for every state


def test_wrong_actor_output_shape_is_refused_with_expected_and_actual():
    class ThreeLogits(nn.Module):
        def __init__(self, obs_shape, num_outputs):
            super().__init__()
            self.layer = nn.Linear(obs_shape[0], 3)

        def forward(self, obs):
            return self.layer(obs)

    cfg = resolve_config(["algo=ppo"])
    with pytest.raises(deeprl.ConfigError) as err:
        make_actor_critic(cfg, make_env("cartpole"), {"actor": ThreeLogits, "critic": WideCritic})
    assert "actor network" in str(err.value) and "expected [2, 2]" in str(err.value) and "got [2, 3]" in str(err.value)
    with pytest.raises(deeprl.ConfigError, match=r"critic network.*expected \[2, 1\].*got \[2, 3\]"):
        make_actor_critic(cfg, make_env("cartpole"), {"actor": LayerNormMLP, "critic": ThreeLogits})


@pytest.mark.slow
@pytest.mark.parametrize(
    "override, message",
    [
        (["algo=ppo", "algo.clip_epsilon=0"], "algo.clip_epsilon: expected"),
        (["algo=ppo", "algo.clip_epsilon=-0.1"], "algo.clip_epsilon: expected"),
        (["algo=a2c", "algo.gamma=1.5"], "algo.gamma: expected"),
        (["algo=reinforce", "algo.gamma=-0.1"], "algo.gamma: expected"),
        (["algo=ppo", "algo.minibatch_size=4096"], "algo.minibatch_size: expected a divisor of algo.frames_per_batch (1024), got 4096"),
        (["algo=ppo", "algo.minibatch_size=300"], "algo.minibatch_size: expected a divisor"),
        (["algo=a2c", "algo.frames_per_batch=100", "env.num_envs=8"], "algo.frames_per_batch: expected a multiple of env.num_envs (8), got 100"),
        (["algo=a2c", "algo.advantage=mc"], "algo.advantage: expected one of"),
    ],
)
def test_bad_values_are_one_clear_line(tmp_path, override, message):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *override)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("algo, env", [("ppo", "gridworld"), ("reinforce", "bandit10")])
def test_course_view_draws_the_policy_and_scores_it(tmp_path, algo, env):
    summary = _learn(tmp_path, algo, "run", "env.num_envs=4", "env.max_episode_steps=20", env=env)
    probs = summary["action_probabilities"]
    assert 0 <= summary["optimal_action_fraction"] <= 1
    assert all(sum(p.values()) == pytest.approx(1.0, abs=1e-3) for p in probs.values())
    if env == "gridworld":
        assert "(1, 1)" in probs and "(4, 3)" not in probs and set(probs["(1, 1)"]) == {"up", "down", "left", "right"}
    else:
        assert list(probs) == ["pull"] and len(probs["pull"]) == 10
    assert (tmp_path / "run" / "policy.png").stat().st_size > 0


def test_compile_and_cudagraph_switches_reach_the_collector_and_are_checked():
    from deeprl.config import policy_acceleration

    assert policy_acceleration(resolve_config(["algo=ppo"])) == {"compile_policy": None, "cudagraph_policy": None}
    assert policy_acceleration(resolve_config(["algo=ppo", "compile=true"]))["compile_policy"] is True
    with pytest.raises(deeprl.ConfigError, match="cudagraphs: CUDA graphs need device=cuda, got device=cpu"):
        resolve_config(["algo=dqn", "cudagraphs=true"])
    with pytest.raises(deeprl.ConfigError, match="has no network to compile"):
        resolve_config(["algo=qlearning", "env=gridworld", "compile=true"])
