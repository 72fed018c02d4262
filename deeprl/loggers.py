"""A run's metrics backend: one of TorchRL's loggers (``torchrl.record.loggers``), picked by
``logger=tensorboard|csv|wandb|mlflow|none`` (keys: :mod:`deeprl.config.loggers`).

Scalars go through the TorchRL logger's ``log_metrics``. What TorchRL's loggers lack is written here,
each place saying so: resuming a run's curve where its checkpoint left it (TensorBoard's
``purge_step``, the CSV rows past it, the same W&B or MLflow run), images (no ``log_image``), GIF
videos (``log_video`` takes a tensor and needs moviepy or torchcodec to encode it, while deeprl
already wrote the GIF) and an HParams entry that a resume replaces instead of adding to.
"""

from __future__ import annotations

import json
import os
import uuid
from pathlib import Path
from typing import Any, Mapping

import numpy as np
from omegaconf import DictConfig, OmegaConf
from torchrl.record.loggers import CSVLogger, Logger, TensorboardLogger

from deeprl.config import ConfigError, flat_keys
from deeprl.config.files import LOGGER_ID_FILE, WANDB_DIR, check_no_links
from deeprl.config.loggers import CSV_DIR, TB_DIR
from deeprl.untrusted import read_json, read_scalars

HPARAMS_DIR = "hparams"  # under tb/: TensorBoard's HParams dashboard reads the run's keys and metrics there


class ResumingTensorboardLogger(TensorboardLogger):
    """TorchRL's TensorboardLogger, its SummaryWriter opened with ``purge_step`` (TorchRL's passes
    none): on resume, the events a killed run wrote past its checkpoint are dropped, so the curve
    continues from the checkpoint instead of doubling back."""

    def __init__(self, exp_name: str, log_dir: str, purge_step: int | None = None):
        self.purge_step = purge_step
        super().__init__(exp_name=exp_name, log_dir=log_dir)

    def _create_experiment(self):
        from torch.utils.tensorboard import SummaryWriter

        return SummaryWriter(log_dir=os.path.join(self.log_dir, self.exp_name), purge_step=self.purge_step)


def purge_csv_rows(scalars_dir: Path, purge_from: int) -> None:
    """Drop the rows at or past frame ``purge_from`` from every ``<tag>.csv`` (TorchRL's CSVLogger
    appends and has no purge step): what TensorBoard's ``purge_step`` does for a resumed run."""
    for path in scalars_dir.rglob("*.csv"):
        rows = [row for step, _, row in read_scalars(path, "resume") if step < purge_from]
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_text("".join(f"{row}\n" for row in rows))
        os.replace(tmp, path)


def saved_logger_id(run_dir: Path, backend: str) -> str | None:
    """The id of the run's W&B or MLflow run from ``logger.json`` (None before its first session)."""
    path = run_dir / LOGGER_ID_FILE
    saved = read_json(path, "resume") if path.exists() else {}
    if not isinstance(saved, dict) or not isinstance(saved.get("id", ""), str):
        raise ConfigError(f"resume: {path} is not a logger's id (expected {{\"backend\": ..., \"id\": \"...\"}})")
    return saved.get("id") if saved.get("backend") == backend else None


def save_logger_id(run_dir: Path, backend: str, run_id: str) -> None:
    """Keep the W&B or MLflow run's id in ``logger.json``, so that a resume continues that run."""
    (run_dir / LOGGER_ID_FILE).write_text(json.dumps({"backend": backend, "id": run_id}) + "\n")


def _make_wandb(cfg: DictConfig, run_dir: Path) -> Logger:
    import wandb
    from torchrl.record.loggers import WandbLogger

    run_id = saved_logger_id(run_dir, "wandb") or uuid.uuid4().hex[:12]
    save_logger_id(run_dir, "wandb", run_id)
    return WandbLogger(
        exp_name=run_dir.name, offline=cfg.mode == "offline", save_dir=str(run_dir), id=run_id,
        project=cfg.project, entity=cfg.entity, mode=cfg.mode, log_env_packages=False,
        # console="off": deeprl already copies what it prints to train.log, and W&B's capture would
        # wrap the same stream again
        settings=wandb.Settings(console="off", quiet=True),
    )


def _make_mlflow(cfg: DictConfig, run_dir: Path) -> Logger:
    import mlflow
    from torchrl.record.loggers import MLFlowLogger

    class ResumingMLFlowLogger(MLFlowLogger):
        """TorchRL's MLFlowLogger starts a new MLflow run each time it is made and never ends it;
        this one continues the run in ``logger.json`` (resume) and ends it on shutdown, so the next
        deeprl run in the same process (deeprl.tune's trials) gets its own."""

        def __init__(self, exp_name: str, tracking_uri: str, artifact_location: str | None):
            self.artifact_location = artifact_location
            super().__init__(exp_name=exp_name, tracking_uri=tracking_uri, artifact_location=artifact_location)

        def _create_experiment(self):
            experiment = mlflow.get_experiment_by_name(self.exp_name)
            self.id = experiment.experiment_id if experiment else mlflow.create_experiment(
                self.exp_name, artifact_location=self.artifact_location)
            saved = saved_logger_id(run_dir, "mlflow")
            active = (mlflow.start_run(run_id=saved) if saved else
                      mlflow.start_run(experiment_id=self.id, run_name=run_dir.name))
            save_logger_id(run_dir, "mlflow", active.info.run_id)
            return active

        def shutdown(self, timeout: float | None = None) -> None:
            mlflow.end_run()
            super().shutdown(timeout)

    uri, artifacts = cfg.tracking_uri, None
    if uri.startswith("sqlite:///"):
        database = Path.cwd() / uri[len("sqlite:///"):]  # a relative path is from the working directory
        database.parent.mkdir(parents=True, exist_ok=True)
        # beside the database, not MLflow's default ./mlruns in whatever directory the run started from
        uri, artifacts = f"sqlite:///{database}", (database.parent / "mlflow-artifacts").as_uri()
    return ResumingMLFlowLogger(exp_name=cfg.experiment, tracking_uri=uri, artifact_location=artifacts)


def open_logger(cfg: DictConfig, run_dir: Path, start_frame: int, resuming: bool) -> "RunLogger":
    """The run's logger for ``cfg.logger``, opened at ``start_frame``: on resume, the frame of the
    checkpoint it resumes from. What was logged at that frame came before the checkpoint was saved
    (a batch logs, evaluates, then saves), so only what is past it is dropped."""
    return RunLogger(cfg.logger.name, _make_torchrl_logger(cfg, run_dir, start_frame + 1, resuming))


def _make_torchrl_logger(cfg: DictConfig, run_dir: Path, purge_from: int, resuming: bool) -> Logger | None:
    name = cfg.logger.name
    if name == "tensorboard":
        return ResumingTensorboardLogger(TB_DIR, str(run_dir), purge_step=purge_from if resuming else None)
    if name == "csv":
        if resuming and (run_dir / CSV_DIR / "scalars").is_dir():
            purge_csv_rows(run_dir / CSV_DIR / "scalars", purge_from)
        return CSVLogger(CSV_DIR, str(run_dir))
    if name == "wandb":
        return _make_wandb(cfg.logger, run_dir)
    if name == "mlflow":
        return _make_mlflow(cfg.logger, run_dir)
    return None


class RunLogger:
    """What a run sends to its logger: scalars, its config, figures, videos and the final metrics.
    With ``logger=none`` every call does nothing (the files in the run directory are still written)."""

    def __init__(self, name: str = "none", logger: Logger | None = None):
        self.name, self.logger = name, logger

    def scalars(self, values: Mapping[str, float], frames: int) -> None:
        if self.logger is not None and values:
            self.logger.log_metrics(dict(values), step=frames)

    def config(self, cfg: DictConfig) -> None:
        """The resolved config, once at the start of a run (not on resume)."""
        if self.name == "tensorboard":
            yaml = OmegaConf.to_yaml(cfg, resolve=True)
            self.logger.experiment.add_text("config", "```yaml\n" + yaml + "\n```", 0)
        elif self.name == "csv":
            self.logger.experiment.add_text("config", OmegaConf.to_yaml(cfg, resolve=True))
        elif self.name in ("wandb", "mlflow"):  # W&B's run config, MLflow's params
            self.logger.log_hparams(run_keys(cfg))

    def image(self, tag: str, path: Path, image: np.ndarray, frames: int) -> None:
        """A figure already saved at ``path`` (TorchRL's loggers have no image method)."""
        if self.name == "tensorboard":
            self.logger.experiment.add_image(tag, image, frames, dataformats="HWC")
        elif self.name == "wandb":
            import wandb

            self.logger.experiment.log({tag: wandb.Image(str(path))})
        elif self.name == "mlflow":
            import mlflow

            mlflow.log_artifact(str(path), "figures")
        # csv: the PNG in the run directory is the record

    def video(self, tag: str, gif: Path, height: int, width: int, frames: int) -> None:
        """A GIF already written at ``gif``: TensorBoard shows a GIF image summary as a video."""
        if self.name == "tensorboard":
            from tensorboard.compat.proto.summary_pb2 import Summary

            image = Summary.Image(height=height, width=width, colorspace=3, encoded_image_string=gif.read_bytes())
            self.logger.experiment.file_writer.add_summary(Summary(value=[Summary.Value(tag=tag, image=image)]), frames)
        elif self.name == "wandb":
            import wandb

            self.logger.experiment.log({tag: wandb.Video(str(gif), format="gif")})
        elif self.name == "mlflow":
            import mlflow

            mlflow.log_artifact(str(gif), "videos")
        # csv: the GIF under videos/ is the record

    def final(self, cfg: DictConfig, run_dir: Path, metrics: dict[str, float], frames: int) -> None:
        """The run's keys and final metrics, one entry per run even after a resume."""
        if self.name == "tensorboard":
            write_hparams(run_dir / TB_DIR / HPARAMS_DIR, run_keys(cfg), metrics, frames)
        elif self.name == "csv":  # texts/hparams0.txt, rewritten on resume (the logger's text counter restarts)
            self.logger.log_hparams({**run_keys(cfg), **metrics})
        elif self.name == "wandb":
            self.logger.experiment.config.update(run_keys(cfg), allow_val_change=True)
            self.logger.experiment.summary.update(metrics)
        elif self.name == "mlflow":
            self.logger.log_metrics(metrics, step=frames)

    def flush(self) -> None:
        if self.logger is not None:
            self.logger.flush()

    def close(self) -> None:
        if self.logger is not None:
            self.logger.shutdown()
        self.name, self.logger = "none", None


def run_keys(cfg: DictConfig) -> dict[str, Any]:
    """The run's keys, flat (``algo.lr``), each a bool, number or string, as the backends take them."""
    return {k: v if isinstance(v, (bool, int, float, str)) else str(v)
            for k, v in flat_keys(OmegaConf.to_container(cfg, resolve=True)).items()
            if not k.startswith(("hydra.", "resume"))}


def write_hparams(directory: Path, keys: dict[str, Any], metrics: dict[str, float], frames: int) -> None:
    """TensorBoard's HParams dashboard: ``keys`` and ``metrics`` in ``directory``, written anew each
    time. TorchRL's ``log_hparams`` (SummaryWriter.add_hparams) adds a new timestamped directory per
    call, so a resumed run would appear twice."""
    from torch.utils.tensorboard import SummaryWriter
    from torch.utils.tensorboard.summary import hparams

    check_no_links(directory.parent.parent, "run directory", others=(WANDB_DIR,))  # checked at the start too; a run can be long
    if directory.is_dir():
        for stale in directory.iterdir():
            stale.unlink()
    with SummaryWriter(str(directory)) as writer:
        for event in hparams(keys, metrics):  # experiment, session start, session end
            writer.file_writer.add_summary(event)
        for tag, value in metrics.items():
            writer.add_scalar(tag, value, frames)
