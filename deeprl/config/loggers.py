"""The loggers' keys (``logger=<name>``): which of TorchRL's logger classes (``torchrl.record.loggers``)
receives a run's scalars, figures and videos, and their settings. Hydra composes ``logger=<name>``
from these dataclasses; :mod:`deeprl.loggers` builds the logger from them."""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass

from deeprl.config.keys import CHOICE, ConfigError, Rule, key, key_rules

TB_DIR = "tb"  # the run directory's TensorBoard events
CSV_DIR = "csv"  # the run directory's CSV scalars and texts


@dataclass
class TensorBoardKeys:
    """Event files in the run's ``tb/`` (TorchRL's TensorboardLogger): ``tensorboard --logdir runs``.
    The format deeprl.compare reads curves from, and the HParams dashboard's entry per run."""

    name: str = key("tensorboard", Rule("str"), "the logger")


@dataclass
class CSVKeys:
    """One CSV file per scalar tag in the run's ``csv/scalars/`` (``<tag>.csv``: frames,value rows;
    TorchRL's CSVLogger), the config and final metrics in ``csv/texts/``. No extra dependency;
    deeprl.compare reads these curves too."""

    name: str = key("csv", Rule("str"), "the logger")


@dataclass
class WandbKeys:
    """Weights & Biases (TorchRL's WandbLogger): offline by default, into the run's ``wandb/``
    (``wandb sync <run>/wandb/offline-run-*`` uploads it later). A resumed run continues its W&B run."""

    name: str = key("wandb", Rule("str"), "the logger")
    project: str = key("deeprl", Rule("str"), "the W&B project")
    mode: str = key("offline", CHOICE("offline", "online"), "offline writes locally only; online needs `wandb login`")
    entity: str | None = key(None, Rule("str_or_null"), "the W&B team or user (null: your default)")


@dataclass
class MLflowKeys:
    """MLflow (TorchRL's MLFlowLogger): one MLflow run per deeprl run, in ``experiment``; figures and
    videos as artifacts. A resumed run continues its MLflow run."""

    name: str = key("mlflow", Rule("str"), "the logger")
    tracking_uri: str = key("sqlite:///runs/mlflow.db", Rule("str"),
                            "where MLflow stores runs (MLflow >= 3.10 needs a database; a relative sqlite path "
                            "is from the working directory): mlflow ui --backend-store-uri <this>")
    experiment: str = key("deeprl", Rule("str"), "the MLflow experiment the run goes into")


@dataclass
class NoLoggerKeys:
    """No metrics backend: summary.json, config.yaml, train.log, figures, videos and checkpoints are
    still written."""

    name: str = key("none", Rule("str"), "the logger")


LOGGER_KEYS = {cls().name: cls for cls in (TensorBoardKeys, CSVKeys, WandbKeys, MLflowKeys, NoLoggerKeys)}
LOGGER_EXTRAS = {"wandb": "wandb", "mlflow": "mlflow"}  # logger -> the package it imports, also the extra's name


def logger_rules(name: str) -> dict[str, Rule]:
    """The rules of ``logger.*`` for logger ``name`` (only ``logger.name`` for an unknown one)."""
    if name not in LOGGER_KEYS:
        return {"logger.name": CHOICE(*LOGGER_KEYS)}
    return key_rules(LOGGER_KEYS[name], "logger.")


def check_logger_installed(name: str) -> None:
    """A logger whose package is missing is refused before the run starts, naming the extra."""
    module = LOGGER_EXTRAS.get(name)
    if module is not None and importlib.util.find_spec(module) is None:
        raise ConfigError(f"logger: logger={name} needs the {module} package: pip install 'deeprl[{module}]'")
