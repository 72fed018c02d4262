"""The real entry point: `python -m deeprl.train` end to end, and its one-line config errors."""

import re
from pathlib import Path

import pytest
import yaml
from conftest import TINY, read_summary, run_cli, scalars, tiny_with
from omegaconf import OmegaConf

from deeprl.config import ConfigError
from deeprl.train import resolve_config

SUMMARY_KEYS = {"algo", "env", "seed", "frames", "wall_seconds", "eval_return_mean", "eval_return_std", "eval_episodes"}
TB_TAGS = {
    "train/episode_return", "train/episode_length", "train/epsilon", "train/fps",
    "train/q_mean", "loss/td", "eval/episode_return",
}


@pytest.mark.slow
def test_train_smoke_writes_the_run_directory(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", "algo=dqn", f"hydra.run.dir={run_dir}", *TINY)
    assert proc.returncode == 0, proc.stderr
    # the last lines name the run directory and the final evaluation
    last = proc.stdout.strip().splitlines()[-2:]
    assert last[0] == f"run directory: {run_dir}"
    assert last[1].startswith("final evaluation: mean return ")
    # plain progress lines when not on a terminal
    assert "[512/512 frames]" in proc.stdout
    # the header names the threads; train.log keeps the header, the config and the progress lines
    assert proc.stdout.startswith("deeprl: dqn on cartpole, seed 0, 512 frames, device cpu, threads 1 (auto)\n")
    log = (run_dir / "train.log").read_text()
    assert log.startswith(proc.stdout.splitlines()[0]) and "config:\n" in log and "batch_size: 32" in log
    assert "[512/512 frames]" in log and log.rstrip().endswith(last[1])

    summary = read_summary(run_dir)
    assert SUMMARY_KEYS <= set(summary)
    assert summary["algo"] == "dqn" and summary["env"] == "cartpole" and summary["seed"] == 0
    assert summary["frames"] == 512 and summary["eval_episodes"] == 2

    config = yaml.safe_load((run_dir / "config.yaml").read_text())
    assert config["algo"]["batch_size"] == 32 and config["total_frames"] == 512  # resolved, with overrides
    assert config["threads"] == 1  # auto, resolved to the number the run used
    assert any((run_dir / "checkpoints").iterdir())

    tags = scalars(run_dir)
    assert TB_TAGS <= set(tags), TB_TAGS - set(tags)
    steps = [s for s, _ in tags["loss/td"]]
    assert steps == sorted(steps) and steps[-1] == 512  # x-axis is environment frames
    # frames/s from the first batch with gradient steps on: warm-up batches run at the env's speed
    assert [s for s, _ in tags["train/fps"]] == steps and steps[0] == 128
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run_dir / "tb"))
    acc.Reload()
    assert "config/text_summary" in acc.Tags()["tensors"]


@pytest.mark.slow
def test_default_run_directory_layout(tmp_path):
    proc = run_cli("deeprl.train", *TINY, "logger=none", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = (tmp_path / "runs" / "dqn-cartpole").iterdir()
    assert run_dir.name.endswith("-s0") and (run_dir / "summary.json").is_file()
    assert not (run_dir / "tb").exists()  # logger=none writes no events


@pytest.mark.parametrize(
    "override, message",
    [
        ("algo=nope", "algo: unknown algo 'nope'; allowed: a2c, active_adp, adp, bandit, behaviour_cloning, dagger, dqn, due"),
        ("env=nope", "env: unknown env 'nope'; allowed: asterix, atari, bandit10, breakout, cartpole, cartpole_gym, catch, chain"),
        ("algo.lr=-0.1", "algo.lr: expected a number > 0, got -0.1"),
        ("algo.lr=fast", "algo.lr: expected a number > 0, got 'fast' (str)"),
        ("algo.gamma=1.5", "algo.gamma: expected a number in [0, 1], got 1.5"),
        ("algo.batch_size=200000", "algo.batch_size: expected <= algo.buffer_size (100000), got 200000"),
        ("total_frames=500", "total_frames: expected > algo.warmup_frames (1000)"),
        ("algo.double_dqn=maybe", "algo.double_dqn: expected true or false, got 'maybe' (str)"),
        ("algo.target_update=sometimes", "algo.target_update: expected one of soft, hard, got 'sometimes'"),
        ("seed=1.5", "seed: expected an integer in [0, 2147483647], got 1.5"),
        ("nonsense=3", "nonsense: unknown config key; the top-level keys here: compile, cudagraphs, device"),
        ("+algo.nonsense=3", "algo.nonsense: unknown config key; the algo.* keys here: algo.batch_size"),
        # a near miss names the key it was probably meant to be, and no +key=value steer
        ("env.max_steps=100", "env.max_steps: unknown config key; did you mean env.max_episode_steps?"),
        ("lr=0.1", "lr: unknown config key; did you mean algo.lr?"),
        ("algo.learning_rate=0.1", "algo.learning_rate: unknown config key; did you mean algo.lr?"),
        ("algo.lrr=0.1", "algo.lrr: unknown config key; did you mean algo.lr?"),
        ("algo=DQN", "algo: unknown algo 'DQN'; did you mean dqn? (names are lower case) allowed: a2c, active_adp"),
        ("algo=dqnn", "algo: unknown algo 'dqnn'; did you mean dqn? allowed: a2c, active_adp"),
        # the env is chosen with env=; an env.name no module registers is named, not its missing keys
        ("env.name=Acrobot-v1", "env.name: expected a registered env (asterix, atari, bandit10, breakout, cartpole, "),
        ("algo.frames_per_batch=100", "algo.frames_per_batch: expected a multiple of env.num_envs (16), got 100"),
        ("device=tpu", "device: expected one of cpu, cuda, auto, got 'tpu'"),
    ],
)
def test_config_errors_name_key_and_allowed_values(override, message):
    with pytest.raises(ConfigError) as err:
        resolve_config([override])
    assert message in str(err.value)
    assert "\n" not in str(err.value) and "+key=value" not in str(err.value)


@pytest.mark.parametrize("override, value", [("total_frames=1e5", 100_000), ("algo.batch_size=6.4e1", 64), ("total_frames=2000.0", 2000)])
def test_an_integer_key_takes_a_float_that_is_a_whole_number(override, value):
    key = override.split("=")[0]
    assert OmegaConf.select(resolve_config([override]), key) == value
    with pytest.raises(ConfigError, match=rf"^{key}: expected an integer >= 1, got 2.5$"):
        resolve_config([f"{key}=2.5e0"])


@pytest.mark.parametrize("override", ["algo=nope", "algo.lr=-1", "nonsense=3", "algo.batch_size=200000"])
def test_cli_config_error_is_one_line_without_traceback(tmp_path, override):
    proc = run_cli("deeprl.train", override, f"hydra.run.dir={tmp_path / 'run'}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("deeprl: error: "), proc.stderr
    assert "Traceback" not in proc.stderr + proc.stdout
    assert not (tmp_path / "run").exists()  # failed before training


def test_tuned_pair_applies_and_cli_still_wins():
    from omegaconf import OmegaConf

    tuned = OmegaConf.load(__import__("deeprl.config").config.CONFIG_DIR / "tuned" / "dqn-cartpole.yaml")
    cfg = resolve_config([])
    assert cfg.algo.lr == tuned.algo.lr and cfg.total_frames == tuned.total_frames
    assert resolve_config(["algo.lr=0.123"]).algo.lr == 0.123


@pytest.mark.slow
def test_evaluate_cli_loads_latest_checkpoint(tmp_path):
    run_dir = tmp_path / "run"
    assert run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "logger=none").returncode == 0
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "3")
    assert proc.returncode == 0, proc.stderr
    assert "mean return" in proc.stdout and "over 3 greedy episodes" in proc.stdout
    bad = run_cli("deeprl.evaluate", str(tmp_path / "missing"))
    assert bad.returncode == 2 and "Traceback" not in bad.stderr


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted((__import__("deeprl.config").config.CONFIG_DIR / "tuned").glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_every_tuned_config_is_applied_and_valid(path, tmp_path):
    from omegaconf import OmegaConf

    from deeprl.config import CONFIG_DIR
    from deeprl.config.envs import ENV_KEYS

    algo, env = path.stem.split("-", 1)
    required = {"gail": lambda: ["algo.demonstrations=demonstrations"],  # checked for a value here; read when training starts
                "rlhf": lambda: [f"algo.sft={_supervised_run(tmp_path, env)}"]}  # its supervised run's config is read
    extra = required[algo]() if algo in required else []
    # an env group's option, or a Gymnasium id (env=gym's tuned configs are keyed by it)
    chosen = [f"env={env}"] if env in ENV_KEYS or (CONFIG_DIR / "env" / f"{env}.yaml").is_file() else ["env=gym", f"env.id={env}"]
    cfg = resolve_config([f"algo={algo}", *chosen, *extra])  # validated: a misspelt key or bad value fails here

    def leaves(d, prefix=""):
        for k, v in d.items():
            yield from leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [(f"{prefix}{k}", v)]

    def applied(path):  # the file's own values over those of the tuned files its defaults list names
        tuned = OmegaConf.to_container(OmegaConf.load(path))
        values = {}
        for name in tuned.pop("defaults", []):
            if name != "_self_":
                values.update(applied(path.parent / f"{name}.yaml"))
        return {**values, **dict(leaves(tuned))}

    for key, value in applied(path).items():
        assert OmegaConf.select(cfg, key) == value, key


def _supervised_run(tmp_path, env: str) -> Path:
    """A run directory with a behaviour-cloning config on ``env`` (its tuned network): what RLHF's
    validation reads of its supervised run."""
    from omegaconf import OmegaConf

    run = tmp_path / "sft"
    run.mkdir()
    OmegaConf.save(resolve_config(["algo=behaviour_cloning", f"env={env}", "algo.expert=expert"]), run / "config.yaml")
    return run


@pytest.mark.slow
@pytest.mark.parametrize("threads, used", [("auto", 1), ("2", 2), ("1", 1)])
def test_threads_key_sets_torchs_intra_op_threads_before_training(tmp_path, threads, used):
    import torch

    import deeprl

    before = torch.get_num_threads()
    try:
        summary = deeprl.learn("dqn", overrides=[*TINY, f"threads={threads}", "logger=none"], run_dir=tmp_path / "run")
        assert torch.get_num_threads() == used
        assert yaml.safe_load((tmp_path / "run" / "config.yaml").read_text())["threads"] == used
        assert f"threads {used}{' (auto)' if threads == 'auto' else ''}\n" in (tmp_path / "run" / "train.log").read_text()
        assert summary["run_dir"] == str((tmp_path / "run").absolute())
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("override, message", [
    ("threads=0", "threads: expected auto or an integer >= 1, got 0"),
    ("threads=many", "threads: expected auto or an integer >= 1, got 'many' (str)"),
])
def test_bad_threads_is_a_config_error(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        resolve_config([override])


def test_api_run_dir_is_absolute_like_the_clis(tmp_path, monkeypatch):
    import deeprl

    monkeypatch.chdir(tmp_path)
    summary = deeprl.learn("dqn", overrides=[*TINY, "logger=none"], run_dir="relative/run")
    assert summary["run_dir"] == str(tmp_path / "relative" / "run")


@pytest.mark.parametrize("args, line", [
    (["algo.lr=-1"], "algo.lr: expected a number > 0, got -1"),
    # the checks that once built an env (6-20 s): a course MDP's ranges, and the actions an algorithm takes
    (["algo=value_iteration", "env=gridworld", "env.noise=2"], "env.noise: expected a probability in [0, 1], got 2"),
    (["algo=qlearning", "env=gridworld", "env.start=[9,9]"],
     "env.start: expected a cell (x, y) of the 4x3 grid off the walls, or 'any', got [9, 9]"),
    (["algo=dqn", "env=pendulum"], "env: dqn needs discrete actions; pendulum's are continuous: use a2c, gail, ppo, "
                                   "recurrent_ppo, reinforce, sac, td3"),
    (["algo=ppo", "env=pendulum", "algo.distribution=categorical"],
     "algo.distribution: 'categorical' needs discrete actions; pendulum's are continuous: use auto, tanh_normal or normal"),
])
def test_a_config_error_and_import_deeprl_answer_without_torch_and_write_nothing(tmp_path, args, line):
    """Validation runs before torch and torchrl are imported (~6 s of the answer otherwise), and a refused
    command leaves no directory behind (Hydra's run directory and its runs/<algo>-<env>/ parent)."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import deeprl\n"
        "assert 'torch' not in sys.modules, 'import deeprl imported torch'\n"
        "from deeprl.train import main\n"
        f"try:\n    main({args!r})\n"
        "except SystemExit as stop:\n    print(stop.code, sorted(m for m in ('torch', 'torchrl') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.stdout.strip() == "2 []", proc.stdout + proc.stderr
    assert proc.stderr.strip() == f"deeprl: error: {line}"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_a_network_refused_at_build_time_leaves_no_directory_behind(tmp_path):
    proc = run_cli("deeprl.train", "+network.hiden_sizes=[8]", cwd=tmp_path)  # checked as the network is built
    assert proc.returncode == 2
    assert proc.stderr.startswith("deeprl: error: network.hiden_sizes: deeprl.nets.MLP takes no 'hiden_sizes'"), proc.stderr
    assert list(tmp_path.iterdir()) == []  # neither runs/dqn-cartpole/<stamp>/ nor its parents
    nested = tmp_path / "a" / "b" / "run"
    assert run_cli("deeprl.train", "+network.hiden_sizes=[8]", f"hydra.run.dir={nested}").returncode == 2
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "kept").mkdir()  # a directory that was there before stays
    assert run_cli("deeprl.train", "+network.hiden_sizes=[8]", f"hydra.run.dir={tmp_path / 'kept' / 'run'}").returncode == 2
    assert [p.name for p in tmp_path.iterdir()] == ["kept"] and not any((tmp_path / "kept").iterdir())


@pytest.mark.slow
def test_resume_of_a_solved_run_trains_on_and_keeps_its_first_solve(tmp_path):
    run_dir = tmp_path / "run"
    solve_early = tiny_with("eval.stop_on_solve=true", "env.solved_return=1")  # any greedy policy solves
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *solve_early)
    assert proc.returncode == 0, proc.stderr
    assert "deeprl: solved at 256 frames" in proc.stdout
    first = read_summary(run_dir)
    assert (first["frames"], first["solve_frames"], first["stopped_on_solve"]) == (256, 256, True)

    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=1024")
    assert proc.returncode == 0, proc.stderr
    assert "solved at" not in proc.stdout.replace("first solved at 256", "")  # no second "solved" claim
    assert "this run first solved at 256 frames; it trains on to total_frames=1024" in proc.stdout
    again = read_summary(run_dir)
    assert (again["frames"], again["solve_frames"], again["stopped_on_solve"]) == (1024, 256, False)


@pytest.mark.slow
def test_hydras_own_composition_takes_a_whole_number_float_too(tmp_path):
    proc = run_cli("deeprl.train", "--cfg", "job", "total_frames=1e5", cwd=tmp_path)  # Hydra's app composes it again
    assert proc.returncode == 0 and "total_frames: 100000\n" in proc.stdout, proc.stderr


@pytest.mark.slow
@pytest.mark.parametrize("args, message", [
    (["-m", "seed=0,1", "algo.lrr=1"], "algo.lrr: unknown config key; did you mean algo.lr?"),
    (["-m", "algo=dqn,ppo2"], "algo: unknown algo 'ppo2'; did you mean ppo? allowed: a2c"),
    (["-m", "seed=0,1", "algo.lr=1e-3,-1"], "algo.lr: expected a number > 0, got -1"),
    (["--cfg", "job", "algo.lrr=1"], "algo.lrr: unknown config key; did you mean algo.lr?"),
    (["algo.lr=nan"], "algo.lr: expected a number > 0, got nan"),
    (["algo.lr=inf"], "algo.lr: expected a number > 0, got inf"),
    (["algo=qlearning", "env=gridworld", "env.start=(9,9)"], "env.start: cannot parse '(9,9)' as a value (lists are written [1,2]"),
    (["network.hidden_sizes=[]"], "network.hidden_sizes: expected a non-empty list of positive integers, got []"),
    (["network.activation=sigmoid"], "network.activation: expected one of relu, tanh, elu, gelu, silu, got 'sigmoid' (str)"),
])
def test_every_path_validates_in_one_line_and_writes_nothing(tmp_path, args, message):
    proc = run_cli("deeprl.train", *args, f"hydra.run.dir={tmp_path / 'run'}", f"hydra.sweep.dir={tmp_path / 'sweep'}")
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.startswith(f"deeprl: error: {message}") and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert not (tmp_path / "run").exists() and not (tmp_path / "sweep").exists()


@pytest.mark.slow
def test_a_valid_multirun_runs_every_point(tmp_path):
    proc = run_cli("deeprl.train", "-m", "seed=0,1", *TINY, "logger=none", f"hydra.sweep.dir={tmp_path / 'sweep'}")
    assert proc.returncode == 0, proc.stderr
    assert sorted(read_summary(d)["seed"] for d in (tmp_path / "sweep").iterdir() if (d / "summary.json").exists()) == [0, 1]


@pytest.mark.slow
def test_a_misspelt_network_key_is_refused_and_a_leftover_default_key_only_noted(tmp_path):
    proc = run_cli("deeprl.train", *TINY, "+network.hiden_sizes=[8]", f"hydra.run.dir={tmp_path / 'a'}")
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("deeprl: error: network.hiden_sizes: deeprl.nets.MLP takes no 'hiden_sizes'; "
                                   "it takes hidden_sizes, activation, layer_norm")


@pytest.mark.slow
def test_a_network_that_does_not_fit_is_refused_before_anything_is_written(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "network._target_=torch.nn.Identity")
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl: error: network: Q-network output shape: expected [2, 2] (batch, 2 outputs) for "
                           "observations [2, 4], got [2, 4]\n")
    assert not run_dir.exists()  # no config.yaml, train.log, run.lock or .hydra/ of a run that never started


def test_a_single_run_composes_its_config_once_and_resolves_its_run_directory(tmp_path, monkeypatch):
    """One composition per command: the one validated before the run is the one trained (Hydra's app,
    which would compose again, is for sweeps and Hydra's own flags and keys)."""
    from deeprl.config import composition
    from deeprl.train import command

    compositions = []
    real = composition.hydra_compose
    monkeypatch.setattr(composition, "hydra_compose", lambda *a, **k: compositions.append(a) or real(*a, **k))
    monkeypatch.setattr(command, "hydra_app", lambda trust, made: pytest.fail("Hydra's app composed the config again"))
    monkeypatch.chdir(tmp_path)
    command.main([*tiny_with("total_frames=128", "algo.warmup_frames=64"), "logger=none",
                "hydra.run.dir=runs/${algo.name}-${env.name}-s${seed}"])
    assert len(compositions) == 1
    assert read_summary(tmp_path / "runs" / "dqn-cartpole-s0")["frames"] >= 128


def test_the_composed_config_is_typed_by_the_keys_dataclasses():
    """The keys' dataclasses compose as OmegaConf structured configs: values convert to their field's
    type as they merge, and a value the type cannot hold is refused there, in the key's own line."""
    from omegaconf.errors import ValidationError

    cfg = resolve_config(["algo.lr=1", "algo.double_dqn=off", "algo=dqn", "env=cartpole"])
    assert isinstance(cfg.algo.lr, float) and cfg.algo.lr == 1.0 and cfg.algo.double_dqn is False
    for node, key, value in ((cfg.algo, "lr", "fast"), (cfg.eval, "episodes", "x"), (cfg.env, "num_envs", 1.5)):
        with pytest.raises(ValidationError):
            setattr(node, key, value)
    with pytest.raises(ConfigError, match=re.escape("env.max_torque: expected a number > 0, got 'x' (str)")):
        resolve_config(["algo=sac", "env=pendulum", "env.max_torque=x"])


def test_a_run_directory_that_cannot_be_resolved_is_one_line_and_nothing_is_written(tmp_path, monkeypatch, capsys):
    from deeprl.train import command

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stopped:
        command.main([*TINY, "hydra.run.dir=runs/${no_such_key}"])
    assert stopped.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("deeprl: error: hydra.run.dir: cannot resolve 'runs/${no_such_key}'") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_resumed_run_s_algorithm_keys_are_its_own_without_naming_its_groups_again(tmp_path):
    """``resume=RUN algo.<key>=...`` composes with the run's algorithm and env: the default
    algorithm (DQN) has no ``algo.clip_epsilon``, and the command line need not say ``algo=ppo``."""
    from omegaconf import OmegaConf

    run_dir = tmp_path / "ppo-run"
    run_dir.mkdir()
    OmegaConf.save(resolve_config(["algo=ppo", "env=pendulum"]), run_dir / "config.yaml")
    cfg = resolve_config([f"resume={run_dir}", "algo.clip_epsilon=0.1"])
    assert (cfg.algo.name, cfg.env.name, cfg.algo.clip_epsilon, cfg.resume) == ("ppo", "pendulum", 0.1, str(run_dir))
    with pytest.raises(ConfigError, match="algo: a resumed run keeps its algo"):
        resolve_config([f"resume={run_dir}", "algo=dqn"])
    with pytest.raises(ConfigError, match="resume: expected a run directory, got 'null'"):
        resolve_config(["resume=null"])


def test_a_run_from_before_the_evaluation_epsilon_key_resumes_with_greedy_evaluations(checkpointed_dqn, tmp_path):
    from conftest import copy_run

    run = copy_run(checkpointed_dqn, tmp_path)
    config = yaml.safe_load((run / "config.yaml").read_text())
    del config["eval"]["epsilon"]  # written before the key existed
    (run / "config.yaml").write_text(yaml.safe_dump(config))
    cfg = resolve_config([f"resume={run}", "total_frames=768"])
    assert cfg.eval.epsilon == 0.0 and cfg.total_frames == 768
