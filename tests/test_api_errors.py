"""The Python API and the evaluate CLI refuse bad arguments with one clear error naming the argument,
what is allowed and what was given (and write nothing first)."""

import pytest
from conftest import TINY, run_cli

import deeprl
from deeprl.envs import make_env


@pytest.mark.parametrize("call, error, message", [
    (lambda: make_env("frozenlake", map_name="9x9"), ValueError, "map_name: expected one of 4x4, 8x8, got '9x9'"),
    (lambda: make_env("cartpole", num_envs=2.5), TypeError, "num_envs: expected an integer >= 1, got 2.5 (float)"),
    (lambda: make_env("cartpole", num_envs=0), ValueError, "num_envs: expected an integer >= 1, got 0"),
    (lambda: deeprl.learn(overrides="algo.lr=1"), TypeError, "overrides: expected a list of 'key=value' strings, got 'algo.lr=1'"),
    (lambda: deeprl.evaluate_run("anywhere", episodes=0), ValueError, "episodes: expected an integer >= 1, got 0"),
])
def test_python_api_errors_name_the_argument(call, error, message):
    with pytest.raises(error) as err:
        call()
    assert str(err.value) == message


def test_learn_refuses_a_network_that_is_not_one_before_writing_anything(tmp_path):
    with pytest.raises(TypeError, match=r"^network: expected a torch.nn.Module, a class or factory .* got 42 \(int\)$"):
        deeprl.learn("dqn", network=42, overrides=TINY, run_dir=tmp_path / "run")
    with pytest.raises(TypeError, match=r"got 'mlp' \(str\)$"):
        deeprl.learn("ppo", network={"actor": "mlp"}, overrides=TINY, run_dir=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_the_config_names_the_map_key_and_the_allowed_maps():
    from deeprl.config import ConfigError
    from deeprl.train import resolve_config

    with pytest.raises(ConfigError, match=r"^env.map_name: expected one of 4x4, 8x8, got '9x9'$"):
        resolve_config(["algo=qlearning", "env=frozenlake", "env.map_name=9x9"])


@pytest.mark.slow
@pytest.mark.parametrize("args, message", [
    (["/nonexistent"], "deeprl: error: run_dir: expected a run directory holding config.yaml, got '/nonexistent'"),
    (["/nonexistent", "--episodes", "0"], "deeprl: error: --episodes: expected an integer >= 1, got '0'"),
])
def test_evaluate_cli_errors_are_one_line_naming_the_argument(args, message):
    proc = run_cli("deeprl.evaluate", *args)
    assert proc.returncode == 2 and proc.stderr.strip() == message, proc.stderr


def test_evaluate_help_is_plain_text():
    proc = run_cli("deeprl.evaluate", "--help")
    assert proc.returncode == 0 and "``" not in proc.stdout and "greedily" in proc.stdout
