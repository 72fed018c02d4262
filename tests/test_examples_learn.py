"""Every custom-network example of the docs (docs/extending.md) and examples/ learns CartPole: a short run of each,
through the same composition as the command a user copies, beats random play by a clear margin.
(The full runs solve it: benchmarks/results/examples-2026-12-14.md has their frames and seconds.)"""

import pytest

import deeprl
from deeprl.envs import make_env
from deeprl.run.evaluator import evaluate_policy
from examples.custom_actor_critic import LayerNormMLP, WideCritic
from examples.custom_network import DuelingQNet

pytestmark = pytest.mark.slow

# Short runs: at these budgets the examples score 100-480 on seeds 0-2 (random play: ~22).
BUDGET = {"dqn": 12_000, "ppo": 16_384}

EXAMPLES = {
    # docs / examples/custom_network.py, the CLI form
    "dueling-cli": ("dqn", None, ["network._target_=examples.custom_network.DuelingQNet", "+network.hidden=128"]),
    # docs / examples/custom_network.py, the Python form
    "dueling-python": ("dqn", DuelingQNet, []),
    # docs / examples/custom_actor_critic.py: one class built twice
    "layernorm-twice": ("ppo", None, ["network._target_=examples.custom_actor_critic.LayerNormMLP"]),
    # ... one shared torso (with the smaller value weight the docs give it)
    "layernorm-shared": ("ppo", None, ["algo.shared_torso=true", "algo.value_coef=0.05",
                                       "network._target_=examples.custom_actor_critic.LayerNormMLP"]),
    # ... two different networks from Python
    "actor-critic-python": ("ppo", {"actor": LayerNormMLP, "critic": WideCritic}, []),
}


@pytest.fixture(scope="module")
def random_return() -> float:
    """The mean return of uniform random actions: each of 200 copies' first episode."""
    return float(evaluate_policy(make_env("cartpole", 200, seed=123), None, 500).mean())


@pytest.mark.parametrize("example", EXAMPLES)
def test_every_example_network_learns_cartpole(tmp_path, example, random_return):
    algo, network, overrides = EXAMPLES[example]
    summary = deeprl.learn(algo, network=network, run_dir=tmp_path / "run", overrides=[
        *overrides, f"total_frames={BUDGET[algo]}", "eval.stop_on_solve=false", "eval.episodes=10",
        "eval.video=false", "checkpoint.replay_buffer=false", "progress=off", "logger=none",
    ])
    assert 15 < random_return < 30
    assert summary["eval_return_mean"] > 4 * random_return, summary["eval_return_mean"]
