"""``python -m deeprl.export``: a run's greedy policy as one ONNX or TorchScript file, whose actions
are deeprl's greedy actions on the env's observations, observation statistics folded in; and the
runs it refuses."""

import pytest
import torch
from conftest import installed, needs, run_cli, tiny_with
from tensordict import TensorDict

import deeprl
from deeprl.algos.experts import run_policy
from deeprl.envs import make_env

PG_TINY = ["total_frames=256", "env.num_envs=2", "algo.frames_per_batch=64", "algo.minibatch_size=32", "algo.epochs=1",
           "eval.episodes=2", "eval.interval_frames=128", "checkpoint.interval_frames=128", "eval.stop_on_solve=false",
           "progress=lines", "logger=none", "eval.video=false", "network.hidden_sizes=[16]"]
OFF_POLICY_TINY = [*tiny_with("logger=none", "eval.video=false", "network.hidden_sizes=[16]")]
RUNS = {  # (algo, env, overrides): discrete and continuous, MLP and CNN
    "dqn-cartpole": ("dqn", "cartpole", OFF_POLICY_TINY),
    "ppo-cartpole": ("ppo", "cartpole", PG_TINY),
    "ppo-pendulum": ("ppo", "pendulum", PG_TINY),
    "sac-pendulum": ("sac", "pendulum", [o for o in OFF_POLICY_TINY if not o.startswith("algo.eps_anneal")]),
    "td3-pendulum": ("td3", "pendulum", [o for o in OFF_POLICY_TINY if not o.startswith("algo.eps_anneal")]),
    "dqn-breakout": ("dqn", "breakout", [o for o in OFF_POLICY_TINY if not o.startswith("network.")]),
    # noisy layers (mu alone in the file), a dueling C51 head (softmax over atoms, then the expectation)
    "rainbow-cartpole": ("rainbow", "cartpole", tiny_with("algo.v_min=0", "algo.v_max=50", "algo.atoms=21",
                                                          base=OFF_POLICY_TINY)),
    "ppo-breakout": ("ppo", "breakout", [o for o in PG_TINY if not o.startswith("network.")]),
}


def _train(name, where):
    algo, env, overrides = RUNS[name]
    run = where / name
    deeprl.learn(algo, env, overrides=list(overrides), run_dir=run)
    return run


def _observations(env_name: str, n: int = 1000) -> torch.Tensor:
    """``n`` observations the env gives under random actions, from 10 copies."""
    torch.manual_seed(1)
    env = make_env(env_name, num_envs=10, seed=1)
    rollout = env.rollout(n // 10, break_when_any_done=False)
    obs = rollout["observation"]
    return obs.reshape(-1, *obs.shape[2:])[:n]


def _greedy(run, env_name, obs):
    policy, _ = run_policy(run, make_env(env_name, num_envs=1, seed=0))
    with torch.no_grad():
        return policy(TensorDict({"observation": obs}, batch_size=obs.shape[:1]))["action"]


def _exported_actions(path, fmt, obs):
    if fmt == "torchscript":
        with torch.no_grad():
            return torch.jit.load(str(path))(obs)
    import onnxruntime

    return torch.from_numpy(onnxruntime.InferenceSession(str(path)).run(None, {"observation": obs.numpy()})[0])


def _round_trip(run, env_name, fmt, tmp_path):
    path = tmp_path / f"{run.name}.{fmt}"
    proc = run_cli("deeprl.export", str(run), "--format", fmt, "--out", str(path))
    assert proc.returncode == 0, proc.stderr
    assert f"exported: {path}" in proc.stdout and "load it: " in proc.stdout
    obs = _observations(env_name)
    expected, got = _greedy(run, env_name, obs), _exported_actions(path, fmt, obs)
    if env_name == "cartpole":  # the torch CartPole's actions are one-hot; the file gives their index, as Gymnasium takes it
        assert torch.equal(expected.sum(-1), torch.ones(1000, dtype=expected.dtype))
        expected = expected.argmax(-1)
        assert "-> action [batch] int64, indices, as gymnasium.spaces.Discrete takes them" in proc.stdout, proc.stdout
    assert got.shape == expected.shape and len(obs) == 1000
    if env_name == "pendulum":  # continuous: the same arithmetic, up to float rounding
        assert torch.allclose(got, expected, atol=1e-5)
    else:
        assert torch.equal(got.to(expected.dtype), expected)
    return got


FORMATS = ["torchscript", pytest.param("onnx", marks=needs("export"))]


@pytest.mark.parametrize("fmt", FORMATS)
def test_an_exported_ppo_policy_acts_as_deeprls_greedy_policy_in_gymnasiums_cartpole(tmp_path, fmt):
    import gymnasium as gym

    actions = _round_trip(_train("ppo-cartpole", tmp_path), "cartpole", fmt, tmp_path)
    env = gym.make("CartPole-v1")  # the file's actions step Gymnasium's own env as they come
    env.reset(seed=0)
    for action in actions[:5]:
        env.step(action.item())


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in RUNS if n != "ppo-cartpole"])
@pytest.mark.parametrize("fmt", FORMATS)
def test_every_deep_agents_exported_policy_acts_as_its_greedy_policy(tmp_path, name, fmt):
    _round_trip(_train(name, tmp_path), RUNS[name][1], fmt, tmp_path)


@pytest.mark.slow
@needs("mujoco")
@pytest.mark.parametrize("fmt", FORMATS)
def test_the_observation_statistics_are_folded_into_the_exported_policy(tmp_path, fmt):
    """On a normalising env the file takes the raw observations: its actions on them equal the greedy
    policy's on the normalised ones."""
    from deeprl.envs.normalisation import observation_normalizer
    from deeprl.evaluate import run_on_its_env

    run = tmp_path / "sac-mujoco"
    deeprl.learn("sac", "mujoco", run_dir=run, overrides=[
        "env.id=HalfCheetah-v5", "env.max_episode_steps=50", "env.normalize_observations=true", "total_frames=512",
        "algo.warmup_frames=128", "algo.frames_per_batch=64", "algo.updates_per_batch=2", "algo.batch_size=32",
        "eval.episodes=2", "eval.interval_frames=256", "checkpoint.interval_frames=256", "network.hidden_sizes=[32,32]",
        "logger=none", "eval.video=false"])
    path = tmp_path / f"policy.{fmt}"
    proc = run_cli("deeprl.export", str(run), "--format", fmt, "--out", str(path))
    assert proc.returncode == 0, proc.stderr
    _, env, policy = run_on_its_env(run, 4, None, None, False, False)
    normalizer = observation_normalizer(env)
    rollout = env.rollout(50, policy, break_when_any_done=False)
    normalised = rollout["observation"].reshape(-1, rollout["observation"].shape[-1])
    raw = normalizer.denorm(TensorDict(observation=normalised))["observation"]
    assert not torch.allclose(raw, normalised)  # the statistics do something
    with torch.no_grad():
        expected = policy(TensorDict({"observation": normalised}, batch_size=normalised.shape[:1]))["action"]
    assert torch.allclose(_exported_actions(path, fmt, raw), expected, atol=1e-4)


def _refused(capsys, *args: str) -> str:
    """What ``python -m deeprl.export ARGS`` prints to stderr, run in this process (one start-up less), after
    checking it exits 2 and prints nothing to stdout."""
    from deeprl.export import main

    capsys.readouterr()
    with pytest.raises(SystemExit) as stop:
        main(list(args))
    out, err = capsys.readouterr()
    assert stop.value.code == 2 and out == "", out + err
    return err


def test_a_tabular_run_a_recurrent_policy_and_a_damaged_checkpoint_are_refused_in_one_line(tmp_path, capsys):
    from deeprl.config import ConfigError

    course = tmp_path / "qlearning"
    deeprl.learn("qlearning", "chain", run_dir=course, overrides=["total_frames=200", "logger=none"])
    assert _refused(capsys, str(course), "--format", "torchscript") == (
        "deeprl: error: run_dir: expected a run whose policy is a network; algo=qlearning's is a table (summary.json's policy)\n")
    recurrent = tmp_path / "recurrent"
    deeprl.learn("recurrent_ppo", "memory", run_dir=recurrent, overrides=[
        "algo.recurrent=gru", "algo.recurrent_size=8", "env.num_envs=4", "algo.frames_per_batch=72", "algo.minibatch_size=72",
        "total_frames=72", "eval.episodes=2", "logger=none", "eval.video=false"])
    for fmt in ("torchscript", "onnx"):
        expected = ("deeprl: error: run_dir: expected a feed-forward policy (observation -> action); this run's is recurrent "
                    "(algo.recurrent=gru: its action depends on a hidden state carried between steps, which the exported file "
                    "has no input for)\n")
        if fmt == "onnx" and not installed("export"):  # the missing extra is said first, before torch loads
            expected = 'deeprl: error: --format: onnx needs the export extra (pip install -e ".[export]")\n'
        assert _refused(capsys, str(recurrent), "--format", fmt) == expected
    # nor is it an expert to imitate: the expert labels observations one by one
    with pytest.raises(ConfigError, match="^algo.expert: expected a run with a feed-forward policy"):
        deeprl.learn("behaviour_cloning", "memory", overrides=[f"algo.expert={recurrent}"], run_dir=tmp_path / "bc")
    run = _train("dqn-cartpole", tmp_path)
    for checkpoint in (run / "checkpoints").iterdir():  # every checkpoint damaged: none verifies
        weights = next(p for p in checkpoint.rglob("*") if p.is_file() and p.stat().st_size > 1000)
        weights.write_bytes(b"\0" * weights.stat().st_size)
    refusal = _refused(capsys, str(run), "--format", "torchscript")
    assert refusal.startswith("deeprl: error: run_dir: ") and refusal.count("\n") == 1, refusal
    assert not (run / "export").exists()

