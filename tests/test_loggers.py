"""logger=tensorboard|csv|wandb|mlflow|none: TorchRL's loggers get the same scalars, the config, the
videos and the final metrics, and a resumed run continues its own curve (and its own W&B or MLflow run)."""

import json

import pytest
from conftest import TINY, needs, read_summary, require, run_cli, scalars

from deeprl.algos import catalogue
from deeprl.config import ConfigError
from deeprl.config.composition import compose
from deeprl.config.validation import validate


def _csv_scalars(run_dir):
    root = run_dir / "csv" / "scalars"
    return {str(p.relative_to(root).with_suffix("")): [(int(s), float(v)) for s, v in
                                                        (row.split(",") for row in p.read_text().splitlines())]
            for p in root.rglob("*.csv")}


@pytest.mark.slow
@needs("compare")  # it ends by comparing the two runs
def test_csv_logger_holds_what_tensorboard_holds_and_a_resume_continues_from_the_checkpoint(tmp_path):
    tb_run, csv_run = tmp_path / "tb", tmp_path / "csv"
    assert run_cli("deeprl.train", f"hydra.run.dir={tb_run}", *TINY, "eval.video=false").returncode == 0
    proc = run_cli("deeprl.train", f"hydra.run.dir={csv_run}", *TINY, "eval.video=false", "logger=csv")
    assert proc.returncode == 0, proc.stderr
    assert not (csv_run / "tb").exists()
    from_csv, from_tb = _csv_scalars(csv_run), scalars(tb_run)
    assert set(from_csv) == set(from_tb) and "eval/episode_return" in from_csv
    for tag, rows in from_tb.items():  # the same seed, the same run: the same points (TensorBoard keeps float32)
        assert [s for s, _ in from_csv[tag]] == [s for s, _ in rows], tag
        if tag == "train/fps":  # wall-clock
            continue
        assert all(abs(a - b) <= 1e-5 * max(1.0, abs(b)) for (_, a), (_, b) in zip(from_csv[tag], rows)), tag
    texts = csv_run / "csv" / "texts"
    assert "seed: 0" in (texts / "config0.txt").read_text()
    assert "hparams/frames: 512.0" in (texts / "hparams0.txt").read_text()

    compared = run_cli("deeprl.compare", str(tmp_path), "--out", str(tmp_path / "cmp"))
    assert compared.returncode == 0, compared.stderr
    table = json.loads((tmp_path / "cmp" / "scores.json").read_text())
    assert [row["runs"] for row in table["groups"]] == [2]  # the logger does not split a group
    alone = run_cli("deeprl.compare", str(csv_run), "--out", str(tmp_path / "cmp-csv"))
    assert alone.returncode == 0, alone.stderr  # its curve came from the CSV files ("no run logged" otherwise)

    # A killed run may have logged past its last checkpoint (512 frames): the resume drops that row.
    with open(csv_run / "csv" / "scalars" / "eval" / "episode_return.csv", "a") as handle:
        handle.write("9999,1.0\n")
    resumed = run_cli("deeprl.train", f"resume={csv_run}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    steps = [s for s, _ in _csv_scalars(csv_run)["eval/episode_return"]]
    # the evaluations up to the checkpoint stay (512: the last periodic one and the final one), then the resumed ones
    assert steps == [256, 512, 512, 768, 768]
    assert sorted(p.name for p in texts.iterdir()) == ["config0.txt", "hparams0.txt"]  # one entry, rewritten
    assert "hparams/frames: 768.0" in (texts / "hparams0.txt").read_text()


@pytest.mark.slow
def test_wandb_runs_offline_into_the_run_directory_and_a_resume_continues_its_run(tmp_path):
    require("wandb")
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "logger=wandb", "eval.video=true")
    assert proc.returncode == 0, proc.stderr
    run_id = json.loads((run_dir / "logger.json").read_text())["id"]
    (offline,) = (run_dir / "wandb").glob(f"offline-run-*-{run_id}")
    record = (offline / f"run-{run_id}.wandb").read_bytes()
    for name in (b"eval/episode_return", b"train/epsilon", b"hparams/eval_return_mean", b"algo.lr"):
        assert name in record
    assert list(offline.glob("files/media/videos/**/*.gif"))  # the evaluation GIF reached W&B

    assert run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768").returncode == 0
    assert json.loads((run_dir / "logger.json").read_text())["id"] == run_id
    assert len(list((run_dir / "wandb").glob(f"offline-run-*-{run_id}"))) == 2  # one W&B run, two sessions


@pytest.mark.slow
def test_mlflow_gets_params_metrics_and_videos_and_a_resume_continues_its_run(tmp_path):
    mlflow = require("mlflow")
    run_dir, uri = tmp_path / "run", f"sqlite:///{tmp_path / 'mlflow.db'}"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "logger=mlflow", f"logger.tracking_uri={uri}",
                   "eval.video=true", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    run_id = json.loads((run_dir / "logger.json").read_text())["id"]
    mlflow.set_tracking_uri(uri)
    client = mlflow.MlflowClient()
    run = client.get_run(run_id)
    assert run.data.params["algo.name"] == "dqn" and run.data.params["seed"] == "0" and run.info.status == "FINISHED"
    assert [a.path for a in client.list_artifacts(run_id, "videos")] == ["videos/eval_video-512.gif"]
    first = [(m.step, m.value) for m in client.get_metric_history(run_id, "eval/episode_return")]
    assert first[-1][0] == 512 and abs(first[-1][1] - read_summary(run_dir)["eval_return_mean"]) < 1e-4

    assert run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768", cwd=tmp_path).returncode == 0
    assert len(client.search_runs([run.info.experiment_id])) == 1
    steps = [m.step for m in client.get_metric_history(run_id, "eval/episode_return")]
    assert steps[: len(first)] == [s for s, _ in first] and steps[-1] == 768
    assert client.get_run(run_id).data.metrics["hparams/frames"] == 768


@pytest.mark.parametrize("logger", ["wandb", "mlflow"])
def test_a_logger_whose_package_is_missing_is_refused_in_one_line_naming_the_extra(logger, monkeypatch):
    cfg = compose([f"logger={logger}"], catalogue())
    monkeypatch.setattr("deeprl.config.loggers.importlib.util.find_spec", lambda name: None)
    with pytest.raises(ConfigError, match=rf"^logger: logger={logger} needs the {logger} package: "
                                          rf"pip install 'deeprl\[{logger}\]'$"):
        validate(cfg, catalogue())
