"""A directory that holds a run is only ever continued by ``resume=`` of it: a fresh run there, a
resume into another directory and an empty ``hydra.run.dir`` are refused in one line, and the run
that was there is left exactly as it was (a fresh run used to overwrite its config and summary,
duplicate its TensorBoard steps and prune only its own checkpoints)."""

import hashlib

import pytest
from conftest import TINY, copy_run, needs, read_summary, run_cli

from deeprl.config import ConfigError


def _contents(run_dir):
    return {str(p.relative_to(run_dir)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(run_dir.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("runs") / "finished"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "eval.video=false")
    assert proc.returncode == 0, proc.stderr
    return run_dir


@pytest.mark.slow
def test_a_fresh_run_in_a_finished_run_s_directory_is_refused_and_leaves_it_as_it_was(finished):
    before = _contents(finished)
    proc = run_cli("deeprl.train", f"hydra.run.dir={finished}", *TINY, "seed=1")
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl: error: run directory: {finished} holds a run already (config.yaml); continue it "
                           f"with resume={finished}, or give this run another hydra.run.dir\n")
    assert _contents(finished) == before


def test_a_resume_into_another_directory_is_refused(finished, tmp_path):
    before = _contents(finished)
    other = tmp_path / "other"
    proc = run_cli("deeprl.train", f"resume={finished}", f"hydra.run.dir={other}", "total_frames=1024")
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl: error: hydra.run.dir: a resumed run goes on in its own directory ({finished}), "
                           f"got {other}\n")
    assert not other.exists() and _contents(finished) == before


def test_an_empty_run_directory_is_refused_and_nothing_is_written(tmp_path):
    proc = run_cli("deeprl.train", "hydra.run.dir=", *TINY, cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == "deeprl: error: hydra.run.dir: expected a run directory, got '' (the working directory is not one)\n"
    assert list(tmp_path.iterdir()) == []


def test_the_python_api_refuses_a_finished_run_s_directory_too(finished):
    import deeprl

    before = _contents(finished)
    with pytest.raises(ConfigError, match=r"^run directory: .* holds a run already \(config.yaml\); continue it with resume="):
        deeprl.learn("dqn", overrides=[*TINY, "logger=none"], run_dir=finished)
    assert _contents(finished) == before


@pytest.mark.slow
def test_a_resume_refuses_a_symlink_in_the_run_directory_and_deletes_nothing_through_it(finished, tmp_path):
    run_dir = copy_run(finished, tmp_path)
    elsewhere = tmp_path / "elsewhere"  # the user's files, outside the run directory
    elsewhere.mkdir()
    (elsewhere / "notes.txt").write_text("mine")
    hparams = run_dir / "tb" / "hparams"
    import shutil

    shutil.rmtree(hparams)
    hparams.symlink_to(elsewhere)  # write_hparams empties tb/hparams on resume: it emptied the link's target
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl: error: run directory: {hparams} is a symbolic link (to {elsewhere}); deeprl writes "
                           f"and deletes only inside {run_dir}, never through a link: remove it\n")
    assert (elsewhere / "notes.txt").read_text() == "mine"


@pytest.mark.slow
def test_the_run_directory_itself_may_be_a_link(finished, tmp_path):
    target = copy_run(finished, tmp_path)
    link = tmp_path / "link"
    link.symlink_to(target)  # a run directory on another disk
    before = read_summary(target)["frames"]
    proc = run_cli("deeprl.train", f"resume={link}", "total_frames=768")
    assert proc.returncode == 0, proc.stderr
    assert before < 768 and read_summary(target)["frames"] == 768  # it went on to the new budget, in the link's target
    assert f"resumed {link}" in proc.stdout or f"resumed {target}" in proc.stdout


@pytest.mark.slow
@needs("tune")
def test_tune_refuses_a_symlink_in_its_directory(tmp_path):
    tune_dir = tmp_path / "study"
    tune_dir.mkdir()
    (tune_dir / "trials.csv").symlink_to(tmp_path / "elsewhere.csv")  # rewritten at the end of every study
    proc = run_cli("deeprl.tune", "algo=dqn", f"tune.dir={tune_dir}", "tune.trials=1")
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl: error: tune.dir: {tune_dir / 'trials.csv'} is a symbolic link (to "
                           f"{tmp_path / 'elsewhere.csv'}); deeprl writes and deletes only inside {tune_dir}, never "
                           "through a link: remove it\n")
    assert not (tmp_path / "elsewhere.csv").exists() and not any((tune_dir).glob("trial-*"))
