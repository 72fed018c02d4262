"""The algorithm contract holds: an algorithm defined here, outside deeprl, joins through the public
contract (one class and its Config dataclass) and trains through the CLI path with everything a
run has; and the layers point one way (the bookkeeping imports no algorithm)."""

import ast
import json
import subprocess
import sys
from dataclasses import dataclass

import pytest
from conftest import REPO, TINY, scalars, tiny_with

import deeprl
from deeprl.algos import algorithms, register, unregister
from deeprl.algos.contract import Loss, OffPolicyAlgorithm, OffPolicyConfig, OnPolicyAlgorithm, OnPolicyConfig
from deeprl.config import FLOAT, INT, MAYBE_FLOAT, UNIT, ConfigError, Rule, key


@dataclass
class TinyQConfig(OffPolicyConfig):
    lr: float = key(1e-3, FLOAT(0.0, low_open=True), "Adam step size")
    gamma: float = key(0.99, UNIT, "discount")


class TinyQ(OffPolicyAlgorithm):
    """One-step Q-learning with replay and no target network: the smallest off-policy algorithm."""

    name = "tiny_q"
    Config = TinyQConfig
    terms = ("td",)

    def __init__(self, cfg, env, network=None):
        import torch
        from tensordict.nn import TensorDictSequential
        from torchrl.modules import EGreedyModule, QValueActor

        from deeprl.nets import build_network

        super().__init__(cfg, env, network)
        spec = env.action_spec_unbatched
        self.net = build_network(cfg.network if network is None else network, env.observation_spec["observation"].shape[1:],
                                 spec.space.n, "Q-network")
        self.actor = QValueActor(self.net, in_keys=["observation"], spec=spec)
        self.exploration = EGreedyModule(spec, eps_init=1.0, eps_end=0.1, annealing_num_steps=256)
        self.policy = TensorDictSequential(self.actor, self.exploration)
        self.optimizer = torch.optim.Adam(self.net.parameters(), lr=cfg.algo.lr)

    def checkpoint_components(self):
        return {"q_network": self.actor, "optimizer": self.optimizer, "exploration": self.exploration}

    def behaviour_policy(self):
        return self.policy

    def eval_policy(self):
        return self.actor

    def collected(self, frames):
        self.exploration.step(frames)

    def update(self, batch):
        import torch

        after = batch["next"]
        taken = (self.net(batch["observation"]) * batch["action"]).sum(-1)  # CartPole's one-hot actions
        with torch.no_grad():
            best_next = self.net(after["observation"]).max(-1).values
            target = after["reward"].squeeze(-1) + self.cfg.algo.gamma * (~after["terminated"]).squeeze(-1) * best_next
        loss_td = (target - taken).square().mean()
        return self.loss_scalars(Loss(loss_td, {"td": loss_td}), self.gradient_step(loss_td, 10.0))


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


def test_every_algorithm_is_registered_beside_its_keys():
    """Each registration (``deeprl/config/algos/<module>.py``) names a class at its import path in
    ``deeprl/algos/<module>.py``, the module of the same name, which takes its attributes from it; every
    concrete class of deeprl/algos/ is registered, or is the base of registered ones."""
    import importlib
    import inspect
    import pkgutil

    import deeprl.algos
    from deeprl.algos.contract import Algorithm
    from deeprl.config.algos import shipped

    entries, classes = shipped(), algorithms()
    assert set(classes) == set(entries) and len(entries) > 20
    assert {entry.family for entry in entries.values()} == {"off_policy", "on_policy", "tabular", "own_loop"}
    for name, entry in entries.items():
        cls = classes[name]
        assert f"{cls.__module__}:{cls.__qualname__}" == entry.build
        assert entry.Config.__module__.rpartition(".")[2] == cls.__module__.rpartition(".")[2], name
        assert (cls.name, cls.Config, cls.family, cls.actions, cls.pixel_network) == (
            name, entry.Config, entry.family, entry.actions, entry.pixel_network)
    registered = {entry.build for entry in entries.values()}
    for module in pkgutil.iter_modules(deeprl.algos.__path__):
        for value in vars(importlib.import_module(f"deeprl.algos.{module.name}")).values():
            if (inspect.isclass(value) and issubclass(value, Algorithm) and not inspect.isabstract(value)
                    and value.__module__ == f"deeprl.algos.{module.name}"):
                path = f"{value.__module__}:{value.__qualname__}"
                assert path in registered or any(issubclass(c, value) and c is not value for c in classes.values()), path


def test_a_class_in_another_family_than_its_registration_is_refused():
    from deeprl.algos.contract import OffPolicyAlgorithm
    from deeprl.config.algos import ALGORITHMS, AlgorithmEntry

    ALGORITHMS["wrong_family"] = AlgorithmEntry("wrong_family", TinyQConfig, f"{__name__}:WrongFamily", "on_policy")
    try:
        with pytest.raises(TypeError, match="WrongFamily is registered as on_policy but subclasses the off_policy family"):
            type("WrongFamily", (OffPolicyAlgorithm,), {"__module__": __name__, "__qualname__": "WrongFamily"})
    finally:
        del ALGORITHMS["wrong_family"]


@dataclass
class TinyPGConfig(OnPolicyConfig):
    gae_lambda: float = key(0.9, UNIT, "GAE's lambda")


class TinyPG(OnPolicyAlgorithm):
    """Advantage actor-critic in four lines: the smallest on-policy algorithm. The family builds the
    actor, the critic, the optimizer and GAE; the algorithm writes its loss."""

    name = "tiny_pg"
    Config = TinyPGConfig
    terms = ("policy", "value")

    def losses(self, batch):
        log_prob = self.actor.get_dist(batch).log_prob(batch["action"])
        loss_policy = -(log_prob * batch["advantage"].squeeze(-1)).mean()
        loss_value = (self.value(batch["observation"]) - batch["value_target"]).square().mean()
        return Loss(loss_policy + loss_value, {"policy": loss_policy, "value": loss_value})


@pytest.mark.slow
def test_an_on_policy_algorithm_defined_here_trains_through_the_cli(tmp_path, monkeypatch, capsys):
    from deeprl.train import main

    register(TinyPG)
    try:
        run_dir = tmp_path / "run"
        monkeypatch.chdir(tmp_path)
        monkeypatch.setattr(sys, "argv", ["deeprl.train"])
        main(["algo=tiny_pg", f"hydra.run.dir={run_dir}", "total_frames=1024", "algo.frames_per_batch=256",
              "env.num_envs=4", "eval.interval_frames=512", "eval.episodes=2", "checkpoint.interval_frames=512",
              "progress=off", "eval.video=false"])
    finally:
        unregister("tiny_pg")
    assert "deeprl: tiny_pg on cartpole, seed 0, 1024 frames" in capsys.readouterr().out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert (summary["algo"], summary["frames"], summary["updates"]) == ("tiny_pg", 1024, 4)  # one update per batch
    curves = scalars(run_dir)
    assert [step for step, _ in curves["loss/policy"]] == [256, 512, 768, 1024]
    assert "train/explained_variance" in curves  # the critic the family built is the one that learns
    newest = max((run_dir / "checkpoints").glob("checkpoint-*"))
    assert {"actor", "critic", "optimizer"} <= {p.name.split("-", 1)[1] for p in (newest / "components").iterdir()}


@dataclass
class AcrobotKeys:
    """Gymnasium's Acrobot-v1: an env added by one module (this file) and its keys, registered once."""

    name: str = key("acrobot", Rule("str"), "the env")
    num_envs: int = key(2, INT(1), "copies in a SyncVectorEnv")
    max_episode_steps: int = key(40, INT(1), "truncation")
    solved_return: float | None = key(None, MAYBE_FLOAT, "none")


def build_acrobot(num_envs: int, device: str, max_episode_steps: int):
    from deeprl.envs import gym_vector

    return gym_vector("Acrobot-v1", num_envs, device, max_episode_steps=max_episode_steps), None


def test_an_env_defined_here_is_one_registration_away_from_training(tmp_path, monkeypatch, capsys):
    """The builder and its keys dataclass, registered with one ``env(...)``: the CLI composes env=acrobot,
    validation refuses an algorithm whose actions it lacks, make_env builds it from the keys' defaults."""
    from deeprl.config.envs import ENV_KEYS, ENVS, env
    from deeprl.envs import make_env
    from deeprl.train import main, resolve_config

    env("test_contract:build_acrobot", "discrete")(AcrobotKeys)
    try:
        assert make_env("acrobot", 3, seed=0).rollout(50).shape == (3, 40)  # the keys' time limit truncates
        with pytest.raises(ConfigError, match="env: td3 needs continuous actions; acrobot's are discrete"):
            resolve_config(["algo=td3", "env=acrobot"])
        run_dir = tmp_path / "run"
        monkeypatch.chdir(tmp_path)
        main([*tiny_with("env.num_envs=2"), "env=acrobot", f"hydra.run.dir={run_dir}", "logger=none",
              "env.max_episode_steps=20"])
    finally:
        ENVS.pop("acrobot"), ENV_KEYS.pop("acrobot")
    assert "deeprl: dqn on acrobot, seed 0, 512 frames" in capsys.readouterr().out
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["env"] == "acrobot" and summary["eval_return_mean"] == -20.0  # never swung up: -1 a step, cut at 20


def test_an_algorithm_missing_a_piece_of_the_contract_is_refused_naming_it():
    class NoLoss(OnPolicyAlgorithm):
        name = "no_loss"
        Config = TinyPGConfig

    class NoPolicy(OffPolicyAlgorithm):
        name = "no_policy"

        def update(self, batch):
            return {}

    with pytest.raises(TypeError, match=r"^register: .*NoLoss does not keep the algorithm contract: it lacks losses\(\)$"):
        register(NoLoss)
    with pytest.raises(TypeError) as refused:
        register(NoPolicy)
    assert str(refused.value).endswith("it lacks behaviour_policy(), checkpoint_components(), eval_policy(), "
                                       "Config (the dataclass of its algo.* keys)")
    assert "no_loss" not in algorithms() and "no_policy" not in algorithms()


def test_every_key_has_its_rule_and_doc_in_one_place():
    from deeprl.config import key_docs, key_rules
    from deeprl.config.envs import ENV_KEYS
    from deeprl.config.run_keys import RunKeys

    for config in [RunKeys, *(cls.Config for cls in algorithms().values()), *ENV_KEYS.values()]:
        docs, rules = key_docs(config), key_rules(config)
        assert docs.keys() == rules.keys() and all(doc.strip() for doc in docs.values()), config


@pytest.mark.slow
def test_the_bookkeeping_imports_no_algorithm():
    code = ("import sys\nimport deeprl.run.directory, deeprl.run.checkpoints, deeprl.config, deeprl.loops.off_policy, deeprl.loops.on_policy\n"
            "print(sorted(m for m in sys.modules if m.startswith('deeprl.algos')))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"


def _imports(path) -> set[str]:
    """Every deeprl module ``path`` imports, at its top or inside a function."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return {name for name in found if name == "deeprl" or name.startswith("deeprl.")}


TOOLS = ("deeprl.compare", "deeprl.bench", "deeprl.tune")
LAYERS = {  # each layer, and what it must not import: nothing above it
    "deeprl/config": ("deeprl.algos", "deeprl.loops", "deeprl.run", "deeprl.train", "deeprl.evaluate", *TOOLS),
    # the one door for bytes from outside: below the config layer's readers, above nothing but its keys
    "deeprl/untrusted.py": ("deeprl.algos", "deeprl.loops", "deeprl.run", "deeprl.envs", "deeprl.nets", "deeprl.train",
                            "deeprl.evaluate", *TOOLS),
    # the course's scoring comes in from the caller, as the other hooks do: the loops know no course MDP
    "deeprl/loops": ("deeprl.algos", "deeprl.tabular", "deeprl.train", *TOOLS),
    # the run's bookkeeping: below the loops and the algorithms
    "deeprl/run": ("deeprl.algos", "deeprl.loops", "deeprl.train", "deeprl.evaluate", *TOOLS),
    "deeprl/run/directory.py": ("deeprl.algos", "deeprl.loops", "deeprl.run.session", "deeprl.run.evaluator", "deeprl.train", *TOOLS),
    "deeprl/run/session.py": ("deeprl.algos", "deeprl.loops", "deeprl.train", *TOOLS),
    "deeprl/run/evaluator.py": ("deeprl.algos", "deeprl.loops", "deeprl.run.session", "deeprl.train", *TOOLS),
    "deeprl/envs": ("deeprl.algos", "deeprl.loops", "deeprl.run", "deeprl.train", *TOOLS),
    "deeprl/nets": ("deeprl.algos", "deeprl.loops", "deeprl.run", "deeprl.train", *TOOLS),
    "deeprl/algos": ("deeprl.train", "deeprl.evaluate", *TOOLS),
}


@pytest.mark.parametrize("layer", sorted(LAYERS))
def test_no_layer_imports_one_above_it(layer):
    root = REPO / layer
    paths = [root] if root.suffix == ".py" else sorted(root.rglob("*.py"))
    upward = {f"{p.relative_to(REPO)} imports {name}" for p in paths for name in _imports(p)
              if name.startswith(LAYERS[layer]) and name.split(".")[:2] in [u.split(".")[:2] for u in LAYERS[layer]]}
    assert not upward, sorted(upward)


def test_the_core_imports_no_tool():
    core = [p for p in (REPO / "deeprl").rglob("*.py") if p.stem not in ("bench", "tune") and "compare" not in p.parts]
    upward = {f"{p.relative_to(REPO)} imports {name}" for p in core for name in _imports(p) if name in TOOLS}
    assert not upward, sorted(upward)


def test_an_algorithm_module_starts_with_its_imports():
    """Every module of deeprl/algos/ imports at its top, torch once where it uses torch, and nothing
    inside a function (the registry is the config layer's, so no module defers torch for it). The
    registry module itself is the one exception: it loads the contract only to check a class."""
    inside, torch_imports = {}, {}
    for path in sorted((REPO / "deeprl" / "algos").glob("*.py")):
        tree = ast.parse(path.read_text())
        deferred = [node.lineno for fn in ast.walk(tree) if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
                    for node in ast.walk(fn) if isinstance(node, (ast.Import, ast.ImportFrom))]
        if deferred and path.name != "__init__.py":
            inside[path.name] = deferred
        if "torch." in path.read_text():
            torch_imports[path.name] = sum(isinstance(node, ast.Import) and [a.name for a in node.names] == ["torch"]
                                           for node in tree.body)
    assert not inside, f"imports inside functions (line numbers): {inside}"
    assert set(torch_imports.values()) == {1}, torch_imports


def test_composing_and_validating_import_no_algorithm_module():
    code = ("import sys\nfrom deeprl.algos import catalogue\nfrom deeprl.config.composition import compose\n"
            "from deeprl.config.validation import validate\n"
            "valid = []\n"
            "for algo in sorted(catalogue().found):\n"
            "    try:\n        validate(compose([f'algo={algo}'], catalogue()), catalogue())\n        valid.append(algo)\n"
            "    except Exception:\n        pass  # its default env is not its kind: refused, as validly\n"
            "print(len(valid), sorted(m for m in sys.modules if m.startswith(('deeprl.algos.', 'torch'))))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 0, proc.stderr
    valid, imported = proc.stdout.strip().split(" ", 1)
    assert int(valid) >= 10 and imported == "[]", proc.stdout


# OnPolicyAlgorithm's own implementations of the contract (and a helper), not points for a subclass to change
ON_POLICY_FAMILY_OWN = {"family", "make_train_env", "value", "eval_components", "update"}


def test_every_on_policy_override_point_is_used_by_an_algorithm_here_and_documented():
    """A point of OnPolicyAlgorithm that no algorithm here changes is one to remove; each one left is
    named in the class's docstring, with who uses it."""
    import re

    from deeprl.algos.contract import OnPolicyAlgorithm

    on_policy = [cls for cls in algorithms().values() if issubclass(cls, OnPolicyAlgorithm)]
    points = {name for name in vars(OnPolicyAlgorithm) if not name.startswith("_")} - ON_POLICY_FAMILY_OWN
    # an attribute a subclass sets per run, in its __init__, counts as changed there
    set_in_init = {name for cls in on_policy for name in re.findall(r"self\.(\w+)(?:, self\.\w+)* = ",
                                                                    (REPO / f"{cls.__module__.replace('.', '/')}.py").read_text())}
    set_in_init |= {name for cls in on_policy for names in re.findall(r"self\.(\w+(?:, self\.\w+)+) = ",
                                                                     (REPO / f"{cls.__module__.replace('.', '/')}.py").read_text())
                    for name in names.replace("self.", "").split(", ")}
    unused = sorted(name for name in points if name not in set_in_init and not any(
        name in vars(k) for cls in on_policy for k in cls.__mro__[:cls.__mro__.index(OnPolicyAlgorithm)]))
    assert not unused, f"override points of OnPolicyAlgorithm no algorithm here uses: {unused}"
    undocumented = sorted(name for name in points if f"``{name}``" not in OnPolicyAlgorithm.__doc__
                          and f":meth:`{name}`" not in OnPolicyAlgorithm.__doc__)
    assert not undocumented, undocumented
