"""The Python API and the evaluate CLI refuse bad arguments with one clear error naming the argument,
what is allowed and what was given (and write nothing first)."""

import pytest
from conftest import TINY, run_cli

import deeprl
from deeprl.envs import make_env


class Corridor:  # a user's env class, passed where deeprl takes a name
    pass


@pytest.mark.parametrize("call, error, message", [
    (lambda: make_env("frozenlake", map_name="9x9"), ValueError, "map_name: expected one of 4x4, 8x8, got '9x9'"),
    (lambda: make_env("cartpole", num_envs=2.5), TypeError, "num_envs: expected an integer >= 1, got 2.5 (float)"),
    (lambda: make_env("cartpole", num_envs=0), ValueError, "num_envs: expected an integer >= 1, got 0"),
    (lambda: deeprl.learn(overrides="algo.lr=1"), TypeError, "overrides: expected a list of 'key=value' strings, got 'algo.lr=1'"),
    (lambda: deeprl.evaluate_run("anywhere", episodes=0), ValueError, "episodes: expected an integer >= 1, got 0"),
    # an env object, not its name: said as such, not as Hydra's failure to parse its repr
    (lambda: deeprl.learn("dqn", env=Corridor()), TypeError,
     "env: expected an env's name (cartpole, ...: deeprl.envs.env_names()), a Gymnasium id, or your gymnasium.Env "
     "(its class, a factory or an instance), got a Corridor"),
    (lambda: deeprl.learn(Corridor), TypeError, "algo: expected an algorithm's name (dqn, ppo, ...: deeprl.algos.algorithms()), got a type"),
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


def _run_without_checkpoints(where, env: str = "cartpole"):
    """A run directory holding a real config (of ``env``) and nothing else."""
    from omegaconf import OmegaConf, open_dict

    from deeprl.train import resolve_config

    cfg = resolve_config([])
    with open_dict(cfg):
        cfg.env.name = env
    where.mkdir()
    OmegaConf.save(cfg, where / "config.yaml")
    return where


@pytest.mark.parametrize("module, args, line", [
    ("deeprl.evaluate", ["nope"], "run_dir: expected a run directory holding config.yaml, got 'nope'"),
    ("deeprl.export", ["nope", "--format", "torchscript"], "run_dir: expected a run directory holding config.yaml, got 'nope'"),
    ("deeprl.export", ["{run}", "--format", "onnx"], '--format: onnx needs the export extra (pip install -e ".[export]")'),
])
def test_evaluate_and_export_refuse_their_arguments_before_importing_torch(tmp_path, module, args, line):
    """Their refusals answer in a fraction of a second (12 s on a loaded machine when torch came first)."""
    import subprocess
    import sys

    run = _run_without_checkpoints(tmp_path / "run")
    args = [a.replace("{run}", str(run)) for a in args]
    code = (
        "import sys\n"
        "sys.modules['onnxscript'] = None  # the export extra, not installed\n"
        f"from {module} import main\n"
        f"try:\n    main({args!r})\n"
        "except SystemExit as stop:\n    print(stop.code, sorted(m for m in ('torch', 'torchrl') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.stdout.strip() == "2 []", proc.stdout + proc.stderr
    assert proc.stderr.strip() == f"deeprl: error: {line}"


def test_evaluating_a_run_whose_env_this_process_has_not_registered_is_one_line(tmp_path):
    """A run of an env its training program registered (``@env`` in a script): one line, exit 2."""
    run = _run_without_checkpoints(tmp_path / "run", env="corridor")
    proc = run_cli("deeprl.evaluate", str(run))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.startswith("deeprl: error: env.name: expected a registered env (asterix, atari, ") and \
        proc.stderr.strip().endswith("got 'corridor'") and proc.stderr.count("\n") == 1, proc.stderr
