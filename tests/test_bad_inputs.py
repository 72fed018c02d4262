"""The bad inputs that were not one line (a probe of 136 found 23): each is now one line naming what
was wrong, exit status 2, no traceback, and nothing written, not even an empty ``runs/`` directory,
wherever the command runs from."""

import pytest
from conftest import needs, require, run_cli


@pytest.fixture
def inputs(tmp_path):
    """Directories the commands are pointed at: damaged, foreign and empty ones."""
    garbage = tmp_path / "inputs" / "garbage"
    garbage.mkdir(parents=True)
    (garbage / "config.yaml").write_text("::: [\n")
    (garbage / "train.log").write_text("")
    listed = tmp_path / "inputs" / "listed"
    listed.mkdir()
    (listed / "config.yaml").write_text("- algo\n- env\n")
    (tmp_path / "inputs" / "plain").mkdir()
    (tmp_path / "inputs" / "space.yaml").write_text("params: [interval(\n")
    return tmp_path / "inputs"


def _summary_run(inputs, summary: str):
    """A run directory as compare reads one (a real config), its summary.json replaced by ``summary``."""
    from omegaconf import OmegaConf

    from deeprl.train import resolve_config

    run = inputs / "sweep" / "run"
    run.mkdir(parents=True)
    OmegaConf.save(resolve_config([]), run / "config.yaml")
    (run / "train.log").write_text("")
    (run / "summary.json").write_text(summary)
    return inputs / "sweep"


BAD = {
    "huge seed": (["deeprl.train", "seed=99999999999999999999999"],
                  "deeprl: error: seed: expected an integer in [0, 2147483647], got 99999999999999999999999"),
    "empty resume": (["deeprl.train", "resume="], "deeprl: error: resume: expected a run directory, got ''"),
    "garbage resume": (["deeprl.train", "resume={inputs}/garbage"],
                       "deeprl: error: resume: {inputs}/garbage/config.yaml is not a run's config (ParserError: "),
    "non-run resume": (["deeprl.train", "resume={inputs}/plain"],
                       "deeprl: error: resume: expected a run directory holding config.yaml, got '{inputs}/plain'"),
    "list resume": (["deeprl.train", "resume={inputs}/listed"],
                    "deeprl: error: resume: {inputs}/listed/config.yaml is not a run's config (expected a mapping "
                    "with algo and env, got a list)"),
    "--cfg jobs": (["deeprl.train", "--cfg", "jobs"], "deeprl: error: --cfg: expected one of job, hydra, all, got 'jobs'"),
    "--cfg alone": (["deeprl.train", "--cfg"], "deeprl: error: --cfg: expected one of job, hydra, all, got ''"),
    "unknown flag": (["deeprl.train", "--unknown-flag"],
                     "deeprl: error: --unknown-flag: not a flag of python -m deeprl.train (expected key=value "
                     "overrides or one of --cfg, "),
    "key twice": (["deeprl.train", "algo.lr=1e-3", "algo.lr=2e-3"],
                  "deeprl: error: algo.lr: given twice ('1e-3', then '2e-3'); give it once"),
    "unset env var": (["deeprl.train", "algo.lr=${oc.env:NOPE_NOT_SET}"],
                      "deeprl: error: algo.lr: cannot resolve its value (KeyError raised while resolving "
                      "interpolation: \"Environment variable 'NOPE_NOT_SET' not found\")"),
    "unclosed list": (["deeprl.train", "algo.lr=[1,2"],
                      "deeprl: error: algo.lr: cannot parse '[1,2' as a value (lists are written [1,2], strings with "
                      "special characters quoted)"),
    "evaluate nothing": (["deeprl.evaluate"],
                         "deeprl: error: run_dir: expected a value, got nothing (python -m deeprl.evaluate --help)"),
    "evaluate --episodes abc": (["deeprl.evaluate", "{inputs}/plain", "--episodes", "abc"],
                                "deeprl: error: --episodes: expected an integer >= 1, got 'abc'"),
    "evaluate --seed -1": (["deeprl.evaluate", "{inputs}/plain", "--seed", "-1"],
                           "deeprl: error: --seed: expected an integer in [0, 2147483647], got '-1'"),
    "evaluate garbage": (["deeprl.evaluate", "{inputs}/garbage"],
                         "deeprl: error: run_dir: {inputs}/garbage/config.yaml is not a run's config (ParserError: "),
    "evaluate non-run": (["deeprl.evaluate", "{inputs}/plain"],
                         "deeprl: error: run_dir: expected a run directory holding config.yaml, got '{inputs}/plain'"),
    "compare garbage": (["deeprl.compare", "{inputs}/garbage"],
                        "deeprl.compare: error: directories: no run below {inputs}/garbage reads as deeprl wrote it: "
                        "{inputs}/garbage: {inputs}/garbage/config.yaml is not a run's config (ParserError: "),
    "compare --stat median": (["deeprl.compare", "{inputs}/plain", "--stat", "median"],
                              "deeprl.compare: error: --stat: invalid choice: 'median' (choose from 'iqm', 'mean')"),
    "compare non-run": (["deeprl.compare", "{inputs}/plain"],
                        "deeprl.compare: error: directories: no deeprl runs (config.yaml and train.log) below "
                        "{inputs}/plain"),
    "tune garbage space": (["deeprl.tune", "tune.space={inputs}/space.yaml"],
                           "deeprl: error: tune.space: {inputs}/space.yaml is not a search-space file (ParserError: "),
    "dqn on pendulum": (["deeprl.train", "algo=dqn", "env=pendulum"],
                        "deeprl: error: env: dqn needs discrete actions; pendulum's are continuous: use "),
    "no such ALE game": (["deeprl.train", "env=atari", "env.id=ALE/NoSuch-v5"],
                         "deeprl: error: env.id: expected an ALE id such as ALE/Pong-v5, got 'ALE/NoSuch-v5' "),
}


# The cases whose command needs an extra: without it, its own one line names the extra instead
EXTRAS_OF_CASE = {"tune garbage space": ("tune",), "no such ALE game": ("atari",)}


@pytest.mark.slow
@pytest.mark.parametrize("case", [pytest.param(case, marks=needs(*EXTRAS_OF_CASE.get(case, ()))) for case in BAD])
def test_a_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, inputs, case):
    args, line = BAD[case]
    args = [a.replace("{inputs}", str(inputs)) for a in args]
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    proc = run_cli(*args, cwd=tmp_path)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith(line.replace("{inputs}", str(inputs))), proc.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # no runs/, no compare/


def test_a_bad_summary_is_one_line(tmp_path, inputs):
    sweep = _summary_run(inputs, "{not json")
    proc = run_cli("deeprl.compare", str(sweep), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"deeprl.compare: error: directories: no run below {sweep} reads as deeprl wrote it: "
                                  f"{sweep / 'run'}: {sweep / 'run' / 'summary.json'} is not valid JSON (JSONDecodeError: ")
    assert proc.stderr.count("\n") == 1
    assert not (sweep / "compare").exists()


@pytest.mark.slow
def test_a_mujoco_id_that_does_not_exist_leaves_no_run_directory(tmp_path):
    require("mujoco")
    proc = run_cli("deeprl.train", "algo=sac", "env=mujoco", "env.id=NoSuch-v5", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.startswith("deeprl: error: env.id: expected a Gymnasium MuJoCo id")
    assert list(tmp_path.iterdir()) == []
