"""The algorithm contract holds: an algorithm defined here, outside deeprl, joins through the public
contract (one class and its Config dataclass) and trains through the CLI path with everything a
run has; and the layers point one way (the bookkeeping imports no algorithm)."""

import json
import subprocess
import sys
from dataclasses import dataclass

import pytest
from conftest import REPO, TINY, scalars

import deeprl
from deeprl.algos import algorithms, register, unregister
from deeprl.algos.contract import OffPolicyAlgorithm, OffPolicyConfig
from deeprl.config import FLOAT, UNIT, ConfigError, key


@dataclass
class TinyQConfig(OffPolicyConfig):
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size")
    gamma: float = key(0.99, UNIT, "discount")


class TinyQ(OffPolicyAlgorithm):
    """One-step Q-learning with replay and no target network: the smallest off-policy algorithm."""

    name = "tiny_q"
    Config = TinyQConfig

    def __init__(self, cfg, env, network=None):
        import torch
        from tensordict.nn import TensorDictSequential
        from torchrl.modules import EGreedyModule, QValueActor
        from torchrl.objectives import DQNLoss

        from deeprl.nets import build_network

        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        net = build_network(cfg.network if network is None else network, env.observation_spec["observation"].shape[1:],
                            spec.space.n, "Q-network")
        self.actor = QValueActor(net, in_keys=["observation"], spec=spec)
        self.exploration = EGreedyModule(spec, eps_init=1.0, eps_end=0.1, annealing_num_steps=256)
        self.policy = TensorDictSequential(self.actor, self.exploration)
        self.loss_module = DQNLoss(self.actor, delay_value=False, action_space=spec)
        self.loss_module.make_value_estimator(gamma=cfg.algo.gamma)
        self.optimizer = torch.optim.Adam(self.loss_module.parameters(), lr=cfg.algo.lr)

    def checkpoint_components(self):
        return {"q_network": self.actor, "optimizer": self.optimizer, "exploration": self.exploration}

    def eval_policy(self):
        return self.actor

    def collected(self, frames):
        self.exploration.step(frames)

    def update(self, batch):
        loss = self.loss_module(batch)["loss"]
        return {"loss/td": loss.detach(), "train/grad_norm": self.gradient_step(loss, 10.0)}


TINY_Q = [o for o in TINY if not o.startswith("algo.eps_anneal_frames")]


@pytest.fixture
def tiny_q():
    register(TinyQ)
    yield TinyQ
    unregister("tiny_q")


@pytest.mark.slow
def test_an_algorithm_defined_outside_deeprl_trains_through_the_cli(tiny_q, tmp_path, monkeypatch, capsys):
    from deeprl.train import main

    run_dir = tmp_path / "run"
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "argv", ["deeprl.train"])  # main() hands Hydra its own argv
    main(["algo=tiny_q", f"hydra.run.dir={run_dir}", *TINY_Q, "algo.lr=0.002"])
    assert "deeprl: tiny_q on cartpole, seed 0, 512 frames" in capsys.readouterr().out
    summary = json.loads((run_dir / "summary.json").read_text())
    # 2 updates in each 64-frame batch from the warm-up's end (128 frames) on: batches 2 to 8
    assert (summary["algo"], summary["frames"], summary["updates"]) == ("tiny_q", 512, 2 * 7)
    assert "lr: 0.002" in (run_dir / "config.yaml").read_text()
    curves = scalars(run_dir)
    assert [step for step, _ in curves["eval/episode_return"]] == [256, 512, 512]  # periodic, then the final one
    assert [step for step, _ in curves["loss/td"]] == list(range(128, 513, 64))  # one point per batch with updates
    newest = max((run_dir / "checkpoints").glob("checkpoint-*"))
    assert any(p.name.endswith("q_network") for p in (newest / "components").iterdir())
    assert deeprl.evaluate_run(run_dir, episodes=2).shape == (2,)


def test_an_outside_algorithms_keys_are_validated_like_deeprls(tiny_q):
    from deeprl.train import resolve_config

    with pytest.raises(ConfigError, match=r"^algo.lr: expected a number > 0, got -1$"):
        resolve_config(["algo=tiny_q", "algo.lr=-1"])
    with pytest.raises(ConfigError, match=r"^algo.lrr: unknown config key"):
        resolve_config(["algo=tiny_q", "+algo.lrr=1"])


def test_the_registry_is_built_from_the_modules():
    found = algorithms()
    assert set(found) == {"dqn", "ppo", "a2c", "reinforce", "value_iteration", "policy_iteration", "qlearning", "sarsa",
                          "expected_sarsa", "linear_q", "due", "adp", "td0", "bandit", "sac", "td3"}
    assert {cls.family for cls in found.values()} == {"off_policy", "on_policy", "tabular"}


def test_every_key_has_its_rule_and_doc_in_one_place():
    from deeprl.config import key_docs, key_rules
    from deeprl.config.envs import ENV_KEYS
    from deeprl.config.run_keys import RunKeys

    for config in [RunKeys, *(cls.Config for cls in algorithms().values()), *ENV_KEYS.values()]:
        docs, rules = key_docs(config), key_rules(config)
        assert docs.keys() == rules.keys() and all(doc.strip() for doc in docs.values()), config


@pytest.mark.slow
def test_the_bookkeeping_imports_no_algorithm():
    code = ("import sys\nimport deeprl.run, deeprl.checkpoints, deeprl.config, deeprl.loops.off_policy, deeprl.loops.on_policy\n"
            "print(sorted(m for m in sys.modules if m.startswith('deeprl.algos')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
