"""The custom-network seam: CLI (_target_), Python API (module or factory), shape checks."""

import pytest
import torch
from conftest import TINY, read_summary, run_cli
from torch import nn

import deeprl
from deeprl.nets import MLP, build_network
from examples.custom_network import DuelingQNet


class ThreeOutputs(nn.Module):
    def __init__(self, obs_shape, num_outputs):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], 3)  # wrong on purpose: CartPole has 2 actions

    def forward(self, obs):
        return self.layer(obs)


@pytest.mark.slow
def test_custom_network_from_the_cli_trains(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli(
        "deeprl.train", f"hydra.run.dir={run_dir}", *TINY,
        "network._target_=examples.custom_network.DuelingQNet", "+network.hidden=32",
    )
    assert proc.returncode == 0, proc.stderr
    assert "takes no activation, hidden_sizes, layer_norm; ignored" in proc.stdout  # the default MLP's keys
    assert read_summary(run_dir)["frames"] == 512
    # and the run can be evaluated from its directory alone, trusting the network it names
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--trust-run-code")
    assert proc.returncode == 0, proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "network",
    [DuelingQNet, lambda obs_shape, num_outputs: DuelingQNet(obs_shape, num_outputs, hidden=16), DuelingQNet((4,), 2, 8)],
    ids=["class", "factory", "module"],
)
def test_custom_network_from_python_trains(tmp_path, network):
    summary = deeprl.learn("dqn", network=network, overrides=[*TINY, "progress=off"], run_dir=tmp_path / "run")
    assert summary["frames"] == 512
    returns = deeprl.evaluate_run(tmp_path / "run", episodes=2, network=network)
    assert returns.shape == (2,)


def test_python_api_network_run_asks_for_the_network_to_evaluate(tmp_path):
    deeprl.learn("dqn", network=DuelingQNet, overrides=[*TINY, "progress=off"], run_dir=tmp_path / "run")
    with pytest.raises(deeprl.ConfigError, match="evaluate it with deeprl.evaluate_run"):
        deeprl.evaluate_run(tmp_path / "run", episodes=2)


def test_wrong_output_shape_is_refused_with_expected_and_actual():
    with pytest.raises(deeprl.ConfigError) as err:
        build_network(ThreeOutputs, (4,), 2, "Q-network")
    assert "expected [2, 2]" in str(err.value) and "got [2, 3]" in str(err.value)


@pytest.mark.slow
def test_wrong_output_shape_from_the_cli_is_one_line(tmp_path):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *TINY, "network._target_=test_networks.ThreeOutputs")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "expected [2, 2]" in lines[0] and "got [2, 3]" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize(
    "override, message",
    [
        ("network._target_=nowhere.Nothing", "network._target_: cannot import 'nowhere.Nothing'"),
        ("network.activation=sigmoidish", "network.activation: expected one of"),
        ("network.hidden_sizes=[64,-1]", "network.hidden_sizes: expected a non-empty list of positive integers"),
    ],
)
def test_bad_network_config_is_one_line(tmp_path, override, message):
    proc = run_cli("deeprl.train", f"hydra.run.dir={tmp_path / 'run'}", *TINY, override)
    assert proc.returncode == 2 and proc.stderr.startswith(f"deeprl: error: {message}"), proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr  # Hydra's own log lines: none


@pytest.mark.slow
def test_an_example_network_named_from_outside_the_repository_is_one_line_saying_where_it_imports_from(tmp_path):
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # neither the repository nor tests/ importable
    proc = subprocess.run([sys.executable, "-m", "deeprl.train", "network._target_=examples.custom_network.DuelingQNet"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl: error: network._target_: cannot import 'examples.custom_network.DuelingQNet' "
                           "(ModuleNotFoundError: No module named 'examples'); the module must be importable from here "
                           "(the current directory or PYTHONPATH: examples/ imports from the repository root)\n")
    assert list(tmp_path.iterdir()) == []


def test_mlp_shapes():
    net = MLP((4,), 3, hidden_sizes=[8, 8])
    assert net(torch.zeros(5, 4)).shape == (5, 3)
    assert sum(isinstance(m, nn.Linear) for m in net.modules()) == 3


def test_the_configs_mlp_rule_names_every_activation_the_mlp_has():
    from deeprl.config import MLP_RULES
    from deeprl.nets import ACTIVATIONS

    assert MLP_RULES["network.activation"].choices == tuple(ACTIVATIONS)
