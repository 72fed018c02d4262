"""``python -m deeprl.compare``: grouping by config minus seed, rliable's statistics on a fixed set of
returns, failed and running runs shown as such, the one-line refusals, and a real sweep compared."""

import fcntl
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import require, run_cli

require("compare")

from omegaconf import OmegaConf  # noqa: E402

from deeprl.compare import compare, find_runs, group_runs  # noqa: E402
from deeprl.train import resolve_config  # noqa: E402

FINALS = {"ppo": [490.0, 500.0, 420.0, 480.0, 500.0, 130.0], "dqn": [300.0, 500.0, 250.0, 410.0, 200.0, 460.0]}


def _fake_run(run_dir, algo, seed, final, overrides=(), finished=True, curve=((1000, 20.0), (2000, 100.0))):
    """A run directory as deeprl.train leaves it: config.yaml, train.log, tb/ events, summary.json."""
    from torch.utils.tensorboard import SummaryWriter

    cfg = resolve_config([f"algo={algo}", f"seed={seed}", *overrides])
    run_dir.mkdir(parents=True)
    OmegaConf.save(cfg, run_dir / "config.yaml")
    (run_dir / "train.log").write_text("deeprl: ...\n")
    with SummaryWriter(str(run_dir / "tb")) as writer:
        for step, value in (*curve, (3000, final)):
            writer.add_scalar("eval/episode_return", value, step)
        writer.add_scalar("train/loss", 1.0, 3000)
    if finished:
        solved = final >= 475
        (run_dir / "summary.json").write_text(json.dumps({
            "eval_return_mean": final, "wall_seconds": 10.0 + seed, "diverged": False, "solved": solved,
            "solve_seconds": 5.0 + seed if solved else None, "solve_frames": 2048 if solved else None}))


def _compare_cli(*args):
    return subprocess.run([sys.executable, "-m", "deeprl.compare", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def _compared(sweep, out) -> dict:
    """scores.json of ``python -m deeprl.compare sweep --out out``, the command as users run it."""
    proc = _compare_cli(sweep, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "scores.json").read_text())


@pytest.fixture
def sweep(tmp_path):
    for algo, finals in FINALS.items():
        for seed, final in enumerate(finals):
            _fake_run(tmp_path / "sweep" / f"{algo}-s{seed}", algo, seed, final)
    return tmp_path / "sweep"


@pytest.mark.slow
def test_runs_are_grouped_by_config_minus_seed_and_labelled_by_what_differs(sweep, tmp_path):
    _fake_run(sweep / "ppo-lr-s0", "ppo", 0, 500.0, ["algo.lr=0.01"])
    groups = group_runs(find_runs([sweep]))
    assert list(groups) == ["dqn", "ppo algo.lr=0.005", "ppo algo.lr=0.01"]  # the env shows when groups span several
    assert [r.seed for r in groups["ppo algo.lr=0.005"]] == [0, 1, 2, 3, 4, 5]


@pytest.mark.slow
def test_the_final_scores_are_rliables_iqm_median_mean_and_gap_with_bootstrap_intervals(sweep, tmp_path):
    from rliable import library, metrics

    result = _compared(sweep, tmp_path / "out")
    rows = {row["group"]: row for row in result["groups"]}
    ppo = np.array(FINALS["ppo"])
    # IQM of 6 runs: the middle half, runs 2.5 to 4.5 of the sorted 6 (scipy's trim_mean at 25%)
    middle = np.sort(ppo)[1:5]  # 420, 480, 490, 500: trim_mean cuts int(0.25 * 6) = 1 from each end
    assert rows["ppo"]["iqm"] == pytest.approx(middle.mean())
    assert rows["ppo"]["median"] == pytest.approx(np.median(ppo))
    assert rows["ppo"]["mean"] == pytest.approx(ppo.mean())
    assert rows["ppo"]["optimality_gap"] == pytest.approx(np.maximum(475 - ppo, 0).mean())
    np.random.seed(0)  # rliable's StratifiedBootstrap resamples with NumPy's global RNG
    _, interval = library.get_interval_estimates({"x": ppo[:, None]}, lambda s: np.array([metrics.aggregate_iqm(s)]),
                                                 reps=2000)
    assert rows["ppo"]["iqm_ci"] == pytest.approx([interval["x"][0][0], interval["x"][1][0]])
    low, high = rows["dqn"]["mean_ci"]
    assert low < np.mean(FINALS["dqn"]) < high
    assert rows["ppo"]["solved_runs"] == 4 and rows["ppo"]["solve_seconds_median"] is None
    (pair,) = result["probability_of_improvement"]
    assert (pair["x"], pair["y"]) == ("dqn", "ppo")
    wins = sum((a > b) + 0.5 * (a == b) for a in FINALS["dqn"] for b in FINALS["ppo"]) / 36
    assert pair["probability"] == pytest.approx(wins)
    for name in ("curves.png", "profile.png", "scores.md", "scores.csv", "scores.json"):
        assert (tmp_path / "out" / name).stat().st_size > 0
    assert any((tmp_path / "out" / "tb").iterdir())


@pytest.mark.slow
def test_a_crashed_run_and_a_running_one_are_shown_not_dropped(sweep, tmp_path):
    _fake_run(sweep / "ppo-s6", "ppo", 6, 0.0, finished=False)
    _fake_run(sweep / "ppo-s7", "ppo", 7, 0.0, finished=False)
    with open(sweep / "ppo-s7" / "run.lock", "a+") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as a live deeprl.train holds it
        result = _compared(sweep, tmp_path / "out")
    statuses = {r["seed"]: r["status"] for r in result["runs"] if r["group"] == "ppo"}
    assert statuses[6] == "crashed" and statuses[7] == "running" and statuses[0] == "finished"
    ppo = next(row for row in result["groups"] if row["group"] == "ppo")
    assert (ppo["runs"], ppo["failed"], ppo["running"]) == (8, 1, 1)
    assert ppo["mean"] == pytest.approx(np.mean(FINALS["ppo"]))  # the finished six only
    table = (tmp_path / "out" / "scores.md").read_text()
    assert f"- {sweep.resolve() / 'ppo-s6'}: crashed" in table and f"- {sweep.resolve() / 'ppo-s7'}: running" in table




@pytest.mark.slow
def test_solved_counts_what_summary_json_says_and_time_to_solve_the_evaluations_during_training(sweep, tmp_path):
    run_dir = sweep / "ppo-s0"  # solved at its final evaluation only: no periodic evaluation reached 475
    summary = json.loads((run_dir / "summary.json").read_text())
    (run_dir / "summary.json").write_text(json.dumps({**summary, "solved": True, "solve_seconds": None, "solve_frames": None}))
    crashed = sweep / "ppo-s5"  # a crash's summary.json: not finished, counted as failed
    (crashed / "summary.json").write_text(json.dumps({"eval_return_mean": None, "wall_seconds": 3.0, "diverged": False,
                                                      "crashed": True, "solved": False}))
    result = _compared(sweep, tmp_path / "out")
    ppo = next(row for row in result["groups"] if row["group"] == "ppo")
    assert (ppo["runs"], ppo["failed"], ppo["solved_runs"], ppo["solved_in_training_runs"]) == (6, 1, 4, 3)
    assert ppo["solve_seconds_median"] is None  # not every run solved during training
    assert {r["seed"]: r["status"] for r in result["runs"] if r["group"] == "ppo"}[5] == "crashed"
    assert "| 4/6 | 3/6 |" in (tmp_path / "out" / "scores.md").read_text()


@pytest.mark.slow
def test_a_group_with_one_evaluation_is_drawn_as_a_marker(sweep):
    from deeprl.compare import draw_curves, read_curves

    _fake_run(sweep / "a2c-s0", "a2c", 0, 300.0, curve=())  # one evaluation: its final one
    runs = find_runs([sweep])
    read_curves(runs, "eval/episode_return")
    axes = draw_curves(group_runs(runs), "eval/episode_return", "mean").axes[0]
    (marker,) = [line for line in axes.get_lines() if line.get_marker() == "o"]
    assert list(marker.get_xdata()) == [3000] and list(marker.get_ydata()) == [300.0]
    assert "a2c (1 seeds)" in [text.get_text() for text in axes.get_legend().get_texts()]


@pytest.mark.slow
def test_a_directory_without_runs_and_a_tag_no_run_logged_are_refused_in_one_line(sweep, tmp_path):
    (tmp_path / "empty").mkdir()
    proc = _compare_cli(tmp_path / "empty")
    assert proc.returncode == 2
    assert proc.stderr == f"deeprl.compare: error: directories: no deeprl runs (config.yaml and train.log) below " \
                          f"{tmp_path / 'empty'}\n"
    proc = _compare_cli(sweep, "--tag", "eval/retrun", "--out", tmp_path / "out")
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl.compare: error: --tag: no run logged 'eval/retrun'; the runs logged: "
                           "eval/episode_return, train/loss\n")


@pytest.mark.slow
def test_groups_on_different_envs_get_a_warning_line_and_a_table_each(sweep, tmp_path):
    _fake_run(sweep / "ppo-gridworld-s0", "ppo", 0, 0.5, ["env=gridworld"])
    proc = _compare_cli(sweep, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ("deeprl.compare: warning: the groups train on different envs (cartpole, gridworld) and "
                           "their returns are not normalised: one table per env, pairs within an env\n")
    table = (tmp_path / "out" / "scores.md").read_text()
    assert "### cartpole" in table and "### gridworld" in table
    pairs = json.loads((tmp_path / "out" / "scores.json").read_text())["probability_of_improvement"]
    assert [(p["x"], p["y"]) for p in pairs] == [("dqn cartpole", "ppo cartpole")]  # several envs: each label names its env


@pytest.mark.slow
def test_normalized_scores_share_one_scale_and_pool_over_envs(tmp_path):
    from scipy.stats import trim_mean

    from deeprl.references import reference_scores

    finals = {"cartpole": [500.0, 260.0, 22.0], "gridworld": [0.70, 0.10, -1.5]}
    for env, values in finals.items():
        for seed, final in enumerate(values):
            _fake_run(tmp_path / "runs" / f"{env}-s{seed}", "dqn", seed, final, [f"env={env}"])
    proc = _compare_cli(tmp_path / "runs", "--normalize", "random,optimal", "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # normalised: no different-env warning
    result = json.loads((tmp_path / "out" / "scores.json").read_text())
    normalized = []
    for row in result["groups"]:
        env = row["env"]
        ref = reference_scores({k[4:]: v for k, v in _flat_env(env).items()})
        expected = [(v - ref["random"]) / (ref["optimal"] - ref["random"]) for v in finals[env]]
        assert row["mean"] == pytest.approx(np.mean(expected)) and row["median"] == pytest.approx(np.median(expected))
        assert row["optimality_gap"] == pytest.approx(np.mean([max(0.0, 1 - e) for e in expected]))  # below 1
        assert result["normalized"][env]["optimal"] == pytest.approx(ref["optimal"])
        normalized += expected
    pooled = result["over_envs"]
    assert pooled["envs"] == ["cartpole", "gridworld"] and pooled["runs_per_env"] == 3
    (method,) = pooled["methods"]
    assert method["method"] == "dqn" and method["iqm"] == pytest.approx(trim_mean(normalized, 0.25))
    assert "Over envs (cartpole, gridworld; the first 3 seeds of each)" in (tmp_path / "out" / "scores.md").read_text()


def _flat_env(env: str) -> dict:
    from deeprl.config import flat_keys

    return {k: v for k, v in flat_keys(OmegaConf.to_container(resolve_config([f"env={env}"]))).items()
            if k.startswith("env.")}


@pytest.mark.slow
def test_normalizing_an_env_without_references_is_refused_in_one_line(sweep, tmp_path):
    proc = _compare_cli(sweep, "--normalize", "random,human")
    assert proc.returncode == 2 and proc.stderr == "deeprl.compare: error: --normalize: expected random,optimal, got 'random,human'\n"
    _fake_run(sweep / "sac-mujoco-s0", "sac", 0, 1500.0, ["env=mujoco"])
    proc = _compare_cli(sweep, "--normalize", "random,optimal")
    assert proc.returncode == 2
    assert proc.stderr.startswith("deeprl.compare: error: --normalize: no reference scores for env 'mujoco'")


@pytest.mark.slow
def test_without_rliable_the_command_names_the_extra(sweep, tmp_path, monkeypatch):
    import builtins

    from deeprl.config import ConfigError

    real_import = builtins.__import__

    def no_rliable(name, *args, **kwargs):
        if name.startswith("rliable"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_rliable)
    with pytest.raises(ConfigError, match=r'^deeprl.compare needs rliable: pip install -e "\.\[compare\]"$'):
        compare([sweep], out=tmp_path / "out")


@pytest.mark.slow
def test_a_real_sweep_is_compared_whole(tmp_path):
    sweep_dir = tmp_path / "multirun"
    tiny = ["total_frames=1024", "env.num_envs=2", "algo.frames_per_batch=512", "eval.episodes=2",
            "eval.interval_frames=512", "checkpoint.interval_frames=512", "eval.video=false"]
    proc = run_cli("deeprl.train", "-m", "algo=ppo,a2c", "seed=0,1", f"hydra.sweep.dir={sweep_dir}",
                   *tiny)
    assert proc.returncode == 0, proc.stderr
    compared = _compare_cli(sweep_dir, "--stat", "mean")
    assert compared.returncode == 0, compared.stderr
    result = json.loads((sweep_dir / "compare" / "scores.json").read_text())
    assert [(g["group"], g["runs"], g["seeds"]) for g in result["groups"]] == [
        ("a2c", 2, 2), ("ppo", 2, 2)]
    assert "4 runs in 2 groups" in compared.stdout


def test_latest_is_the_newest_sweep_under_multirun(tmp_path, monkeypatch):
    from deeprl.compare import latest_sweep
    from deeprl.config import ConfigError

    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"^--latest: expected a sweep under multirun/"):
        latest_sweep()
    for day, time in (("2026-12-14", "23-59-00"), ("2026-12-15", "00-10-00"), ("2026-12-15", "00-09-00")):
        (tmp_path / "multirun" / day / time / "0").mkdir(parents=True)
    assert latest_sweep() == tmp_path.joinpath("multirun", "2026-12-15", "00-10-00").relative_to(tmp_path)


@pytest.mark.slow
def test_a_symlinked_compare_directory_is_refused_and_nothing_is_written_through_it(sweep, tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (sweep / "compare").symlink_to(elsewhere)
    proc = _compare_cli(sweep)
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl.compare: error: --out: {sweep / 'compare'} is a symbolic link (to {elsewhere}); "
                           "deeprl.compare writes only into a directory of its own, never through a link: remove it "
                           "or give --out\n")
    assert list(elsewhere.iterdir()) == []


BAD_SUMMARIES = {  # what a summary.json from elsewhere may hold, and the line that skips its run
    "a string": ({"eval_return_mean": "abc"}, "eval_return_mean: expected a finite number within ±1e+150, or null, "
                                              'got "abc"'),
    "null, not crashed": ({"eval_return_mean": None}, "eval_return_mean: expected a number for a run that neither "
                                                      "crashed nor diverged, got null"),
    "missing": ({"eval_return_mean": ...}, "eval_return_mean: expected a finite number within ±1e+150, or null, got "
                                           "nothing (the key is missing)"),
    "huge": ({"eval_return_mean": 1.7e308}, "eval_return_mean: expected a finite number within ±1e+150, or null, got "
                                            "1.7e+308"),
    "no wall-clock": ({"wall_seconds": ...}, "wall_seconds: expected a number >= 0, got nothing (the key is missing)"),
    "crashed as a string": ({"crashed": "no"}, 'crashed: expected true or false, got "no"'),
}


def test_a_run_whose_summary_is_not_what_deeprl_writes_is_skipped_with_the_file_and_the_key(sweep):
    bad = sweep / "ppo-s0" / "summary.json"
    written = json.loads(bad.read_text())
    for case, (change, why) in BAD_SUMMARIES.items():
        summary = {**written, **change}
        bad.write_text(json.dumps({k: v for k, v in summary.items() if v is not ...}))
        skipped = []
        runs = find_runs([sweep], skipped)
        assert skipped == [f"{sweep / 'ppo-s0'}: {bad}: {why}"], case
        assert sweep / "ppo-s0" not in {r.path for r in runs} and len(runs) == sum(map(len, FINALS.values())) - 1


def test_nan_infinity_a_list_seed_and_a_bad_csv_row_skip_their_runs(sweep, tmp_path):
    (sweep / "ppo-s0" / "summary.json").write_text('{"eval_return_mean": NaN, "wall_seconds": 1.0}')
    (sweep / "ppo-s1" / "summary.json").write_text('{"eval_return_mean": 1e400, "wall_seconds": 1.0}')
    config = OmegaConf.load(sweep / "ppo-s2" / "config.yaml")
    config.seed = [1, 2]
    OmegaConf.save(config, sweep / "ppo-s2" / "config.yaml")
    csv_run = sweep / "ppo-s3"
    shutil.rmtree(csv_run / "tb")
    (csv_run / "csv" / "scalars" / "eval").mkdir(parents=True)
    (csv_run / "csv" / "scalars" / "eval" / "episode_return.csv").write_text("1000,20.0\nabc,def\n")
    proc = _compare_cli(sweep, "--out", tmp_path / "out")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    for expected in (f"skipped {sweep / 'ppo-s0'}: {sweep / 'ppo-s0' / 'summary.json'} is not valid JSON (ValueError: "
                     "NaN is not a number JSON has",
                     f"skipped {sweep / 'ppo-s1'}: {sweep / 'ppo-s1' / 'summary.json'} is not valid JSON (ValueError: "
                     "1e400 is not a finite number",
                     f"skipped {sweep / 'ppo-s2'}: {sweep / 'ppo-s2' / 'config.yaml'}: seed: expected an integer, got [1,2]",
                     f"skipped {csv_run}: {csv_run / 'csv/scalars/eval/episode_return.csv'}: row 2: expected step,value "
                     "(two numbers), got 'abc,def'"):
        assert any(line.startswith(f"deeprl.compare: {expected}") for line in lines), (expected, lines)
    result = json.loads((tmp_path / "out" / "scores.json").read_text())
    assert next(row for row in result["groups"] if row["group"] == "ppo")["runs"] == len(FINALS["ppo"]) - 4
