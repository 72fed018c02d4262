"""The run directory and everything written into it: the resolved config, ``train.log``, the
logger (TensorBoard and TorchRL's others), figures and videos, checkpoints (registered and, when
resuming, restored) and ``summary.json``; and the ways a run stops (interrupted, diverged, a worker
died)."""

from __future__ import annotations

import contextlib
import json
import os
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from torchrl.checkpoint import Checkpoint, CheckpointError, GlobalRNGState, RunCheckpointer, StopOnSignal

from deeprl.config import CONFIG_FILE, ConfigError, error_line
from deeprl.config.files import (
    CHECKPOINT_DIR,
    LOCK_FILE,
    LOG_FILE,
    SUMMARY_FILE,
    VIDEO_DIR,
    WANDB_DIR,
    Trust,
    check_no_links,
    check_run_dir,
    clear_stopped_run,
    stopped_before_first_checkpoint,
)
from deeprl.loggers import RunLogger, open_logger
from deeprl.run.checkpoints import (
    DIGESTS,
    FREE_SPACE,
    NoSpace,
    add_file_digests,
    is_disk_full,
    newest_verified,
    remove_stale_staging,
    unloadable,
)
from deeprl.run.lock import lock_run_dir
from deeprl.run.signals import Signalled, raise_signalled, signalled_in

# the final metrics every logger gets (TensorBoard: in its HParams dashboard)
HPARAMS_METRICS = ("eval_return_mean", "solve_seconds", "solve_frames", "frames", "wall_seconds")




def atomic_write_text(path: Path, text: str) -> None:
    """Write via a temporary file and rename, so a killed run never leaves half a file (nor, on a full
    disk, the temporary one; nor after a signal between the write and the rename, which would leave a
    directory that "nothing was written" to)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except BaseException:  # OSError, and Signalled (a BaseException, as KeyboardInterrupt)
        tmp.unlink(missing_ok=True)
        raise


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the run finished its batch, saved a checkpoint and stopped."""

    def __init__(self, signal_name: str, frames: int, run_dir: Path):
        super().__init__(f"interrupted at {frames} frames; resume with: python -m deeprl.train resume={run_dir}")
        self.signal_name, self.frames = signal_name, frames


class StopAtBatchEnd(StopOnSignal):
    """TorchRL's StopOnSignal (the first SIGINT or SIGTERM asks the loop to stop at its batch's end,
    with a checkpoint), whose second signal raises :class:`deeprl.run.signals.Signalled` instead of a
    ``KeyboardInterrupt``, so that the CLI says it in one line."""

    def __call__(self, signal_number: int, frame: Any) -> None:
        if self.requested:
            raise_signalled(signal_number, frame, twice=True)
        super().__call__(signal_number, frame)


class WorkerDied(RuntimeError):
    """A collection worker process is gone (``collector.workers``); the run stops, its last
    checkpoint as it was."""


class Diverged(RuntimeError):
    """A loss or gradient norm became non-finite; the run stopped and ``summary.json`` says so."""


class _Tee:
    """A text stream that writes to ``stream`` and to ``log`` (what Python's stdout lacks: a copy
    of everything a run prints, tables and notes included, in its ``train.log``)."""

    def __init__(self, stream, log):
        self.stream, self.log = stream, log

    def write(self, text: str) -> int:
        with contextlib.suppress(OSError):  # a full disk loses the log's copy, not the console's
            self.log.write(text)
        return self.stream.write(text)

    def flush(self) -> None:
        with contextlib.suppress(OSError):
            self.log.flush()
        self.stream.flush()

    def __getattr__(self, name: str):  # isatty, encoding, fileno, ...: the console's
        return getattr(self.stream, name)


def _writer(err: OSError, run_dir: Path, logger: str) -> str:
    """What wrote when ``err`` found the disk full: a file of the run directory, else the run's
    ``logger`` (TensorBoard's event writer reports from its own thread, with no file name)."""
    if err.filename:
        path = Path(err.filename)
        return str(path.relative_to(run_dir)) if path.is_relative_to(run_dir) else str(path)
    return f"logger {logger}"


class Run:
    """A run directory and everything written into it.

    Layout: ``config.yaml`` (resolved), ``train.log`` (what the run printed: its header, the
    config, progress lines, the final evaluation; appended to on resume), ``tb/`` (TensorBoard
    events), ``checkpoints/`` (rotated, atomic TorchRL checkpoints) and ``summary.json``.
    """

    def __init__(self, cfg: DictConfig, run_dir: str | Path, trust: Trust = Trust()):
        self.cfg, self.trust = cfg, trust  # trust: what the user's flags let a resumed directory do
        check_run_dir(run_dir, cfg.get("resume"))  # before anything is written: a run's directory is its own
        self.dir = Path(run_dir).absolute()  # summary.json's run_dir, the same from the CLI and the API
        self.resuming = bool(cfg.get("resume"))
        self.verified: dict = {}  # checkpoints hashed once: checked here, chosen again as the run restores
        if self.resuming:  # a resume with no checkpoint to load is refused before anything is written
            newest_verified(self.dir / CHECKPOINT_DIR, "resume", load_unverified=trust.unverified, known=self.verified,
                            quiet=True)
        fresh = not self.dir.exists()
        self.dir.mkdir(parents=True, exist_ok=True)
        check_no_links(self.dir, "run directory", others=(WANDB_DIR,))  # deeprl writes and prunes in it: never through a link
        self.lock = None
        try:
            self.lock = lock_run_dir(self.dir)  # before anything is written
            if not self.resuming and stopped_before_first_checkpoint(self.dir):
                cleared = clear_stopped_run(self.dir)
                print(f"deeprl: note: {self.dir} held a run that stopped before its first checkpoint; removed its "
                      f"{', '.join(cleared)} and started over", flush=True)
            atomic_write_text(self.dir / CONFIG_FILE, OmegaConf.to_yaml(cfg, resolve=True))
            self.log_file = open(self.dir / LOG_FILE, "a", encoding="utf-8")
        except OSError as err:
            if not is_disk_full(err):
                raise
            if self.lock is not None:  # a fresh run leaves nothing of itself; a resumed one its directory as it was
                self.lock.close()
                if not self.resuming:
                    (self.dir / LOCK_FILE).unlink(missing_ok=True)
            raise NoSpace(self.dir, what="run directory", started=self.resuming) from None
        except Signalled:  # before the config was written, the run has not begun: its lock file goes too
            if not self.resuming and not (self.dir / CONFIG_FILE).exists() and (self.lock is not None or fresh):
                if self.lock is not None:
                    self.lock.close()
                (self.dir / LOCK_FILE).unlink(missing_ok=True)  # fresh: no other process's lock, even half-taken
            raise
        self.started = time.monotonic()
        self.wall_before = 0.0  # wall-clock of earlier sessions of this run (resume)
        self.logger = RunLogger()  # logger=none until open_logger
        self.checkpointer: RunCheckpointer | None = None
        self.state: dict | None = None  # the counters register_and_restore() registered (frames, updates, ...)
        self.stop: StopOnSignal | None = None  # set while the deep agents' loops run (deeprl.train)

    def close(self) -> None:
        """Close the logger (still open after an interruption or an error) and ``train.log``, and let
        another process have the directory."""
        try:
            self.logger.close()
        except OSError as err:  # the logger's last events did not fit: the run stops as at a checkpoint that did not
            if not is_disk_full(err):
                raise
            raise NoSpace(self.dir, what=f"logger {self.cfg.logger.name}") from None
        finally:
            with contextlib.suppress(OSError):  # a full disk: what could not be flushed is lost, the lock still goes
                self.log_file.close()
            self.lock.close()  # closing the file releases its flock

    @contextlib.contextmanager
    def printing_to_log(self):
        """While inside, everything printed to stdout is also appended to ``train.log``."""
        stdout, thread_hook = sys.stdout, threading.excepthook
        sys.stdout = _Tee(stdout, self.log_file)

        def quiet_when_disk_full(args) -> None:
            # TensorBoard's event writer thread dies of a full disk with Python's traceback on stderr, and its
            # SummaryWriter raises the same error in this thread at its next write: that one is the run's line
            if not is_disk_full(args.exc_value):
                thread_hook(args)

        threading.excepthook = quiet_when_disk_full
        try:
            yield
        except (ConfigError, Diverged, Interrupted, NoSpace, WorkerDied) as err:  # the CLI prints it to stderr; the log keeps it too
            with contextlib.suppress(OSError):  # a full disk: the console still gets it
                self.log_file.write(f"deeprl: {'' if isinstance(err, Interrupted) else 'error: '}{err}\n")
            raise
        except OSError as err:
            if not is_disk_full(err):  # a crash, below
                self._crashed(err)
                raise
            # another writer filled the disk: whatever write found it full (the logger's events, a figure, the
            # summary) stops the run as a checkpoint that does not fit does, its checkpoints as they were
            full = NoSpace(self.dir, what=_writer(err, self.dir, self.cfg.logger.name))
            with contextlib.suppress(OSError):
                self.log_file.write(f"deeprl: error: {full}\n")
            raise full from None
        except Exception as err:  # a crash: its traceback in train.log, its end in summary.json; the CLI says one line
            signalled = signalled_in(err)
            if signalled is not None:  # a signal that a library's clean-up turned into another error
                self._interrupted_at_once(signalled)
                raise signalled from None
            self._crashed(err)
            raise
        except Signalled as err:  # no batch to finish (before the loop, a tabular run, a second signal)
            self._interrupted_at_once(err)
            raise
        finally:
            sys.stdout, threading.excepthook = stdout, thread_hook
            with contextlib.suppress(OSError):
                self.log_file.flush()

    def _interrupted_at_once(self, err: Signalled) -> None:
        with contextlib.suppress(OSError):
            self.log_file.write(f"deeprl: interrupted ({err}) at once\n")

    def _crashed(self, err: Exception) -> None:
        with contextlib.suppress(OSError):
            self.log_file.write("deeprl: the run crashed:\n" + "".join(traceback.format_exception(err)))
            self.log_file.flush()
        with contextlib.suppress(Exception):  # the crash is what the caller hears of, not a failure to record it
            self.finish_crashed(err)

    # ---- the logger (TensorBoard, CSV, W&B, MLflow: deeprl.loggers) -----------------------------
    def open_logger(self, start_frame: int) -> None:
        """Open the run's logger at ``start_frame``; on resume, what a killed run logged past the
        checkpoint is dropped so the curve continues from the checkpoint."""
        self.logger = open_logger(self.cfg, self.dir, start_frame, self.resuming)
        if not self.resuming:
            self.logger.config(self.cfg)

    def log(self, scalars: Mapping[str, float | torch.Tensor | None], frames: int) -> dict[str, float]:
        """Log each scalar at ``frames`` (non-finite ones too: a NaN is reported, not dropped); returns
        them as floats (one sync each)."""
        logged = {tag: float(value.item() if isinstance(value, torch.Tensor) else value)
                  for tag, value in scalars.items() if value is not None}
        self.logger.scalars(logged, frames)
        return logged

    def log_figure(self, name: str, figure, frames: int) -> Path:
        """Save a matplotlib figure as ``<name>.png`` in the run directory and log it as the image
        ``figures/<name>``. Returns the PNG's path."""
        import matplotlib.pyplot as plt
        from PIL import Image

        path = self.dir / f"{name}.png"
        figure.savefig(path, dpi=100)
        plt.close(figure)
        self.logger.image(f"figures/{name}", path, np.asarray(Image.open(path).convert("RGB")), frames)
        return path

    def log_video(self, name: str, frames: list, step: int, fps: int = 15, max_frames: int = 150) -> Path:
        """Save RGB frames as an animated GIF under ``videos/`` and log it as the video ``name``."""
        from PIL import Image

        frames = frames[:: -(-len(frames) // max_frames)]  # long episodes: every k-th frame
        path = self.dir / VIDEO_DIR / f"{name.replace('/', '_')}-{step}.gif"
        path.parent.mkdir(parents=True, exist_ok=True)
        # Our frames have few colours: index them into one shared palette (no per-frame quantising).
        video = np.stack(frames).astype(np.int32)
        codes = (video[..., 0] << 16) | (video[..., 1] << 8) | video[..., 2]
        present = np.flatnonzero(np.bincount(codes.ravel(), minlength=1 << 24))
        if len(present) > 256:
            images = [Image.fromarray(f).quantize(256) for f in frames]
        else:
            lookup = np.zeros(1 << 24, dtype=np.uint8)
            lookup[present] = np.arange(len(present), dtype=np.uint8)
            palette = np.stack([present >> 16, (present >> 8) & 255, present & 255], -1).astype(np.uint8)
            images = []
            for frame in lookup[codes]:
                image = Image.fromarray(frame, mode="P")
                image.putpalette(palette.flatten().tolist())
                images.append(image)
        images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0)
        self.logger.video(name, path, *frames[0].shape[:2], step)
        return path

    # ---- checkpoints ------------------------------------------------------------------------
    def register_and_restore(self, run_state: dict, **components: Any) -> dict:
        """Register components (modules, optimizer, buffer, ...) and, when resuming, restore them.

        ``run_state`` is a JSON dict of counters (frames, updates, ...) restored in place.
        Returns ``run_state``.
        """
        self.state = run_state
        cfg = self.cfg.checkpoint
        if not cfg.replay_buffer:
            components.pop("replay_buffer", None)
        checkpoint = add_file_digests(Checkpoint(run_state=run_state, rng=GlobalRNGState(), **components))
        ckpt_dir = self.dir / CHECKPOINT_DIR
        for stale in remove_stale_staging(ckpt_dir) if ckpt_dir.is_dir() else ():
            killed = "a pruning" if ".delete-" in stale.name else "a save"
            print(f"deeprl: removed {stale.name}, left by {killed} that was killed", flush=True)
        optional = ("replay_buffer", DIGESTS, FREE_SPACE)  # a checkpoint from before them still resumes
        required = set(checkpoint.components) - {*optional, "config", "rng"}
        self.checkpointer = RunCheckpointer(
            checkpoint,
            directory=ckpt_dir,
            interval=cfg.interval_frames,
            keep_last=cfg.keep_last,
            optional=optional,
            resume_path=newest_verified(ckpt_dir, "resume", reject=True, load_unverified=self.trust.unverified,
                                        required=required, known=self.verified) if self.resuming else None,
        )
        if self.resuming:
            try:
                self.checkpointer.restore()
            except CheckpointError as err:  # a component that does not fit this run: one line, not a traceback
                raise unloadable(self.checkpointer.resume_path, "resume", err) from None
            # the checkpoint's run_state dict is updated in place by the JSON adapter
            self.wall_before = float(run_state.get("wall_seconds", 0.0))
            print(f"deeprl: resumed {self.dir} at {run_state['frames']} frames", flush=True)
        return run_state

    def save_checkpoint(self, run_state: dict, force: bool = False) -> None:
        if self.checkpointer is None:
            return
        run_state["wall_seconds"] = self.wall_seconds()
        try:
            self.checkpointer.save(int(run_state["frames"]), force=force)
        except NoSpace:  # checked before any tensor was written; TorchRL removed the staging directory
            raise
        except OSError as err:  # a file write that found the disk full: the same, the rotation is as it was
            if not is_disk_full(err):
                raise
            raise NoSpace(self.dir) from None

    # ---- summary ----------------------------------------------------------------------------
    def wall_seconds(self) -> float:
        return self.wall_before + time.monotonic() - self.started

    def finish_diverged(self, state: dict, quantity: str, value: float) -> dict:
        """``summary.json`` for a run stopped by a non-finite ``quantity``: no final evaluation."""
        return self._write_summary(
            state["frames"], eval_return_mean=None, eval_return_std=None, eval_episodes=0, eval_returns=[],
            solved=False, diverged=True, diverged_at_frames=int(state["frames"]), diverged_quantity=quantity,
            diverged_value=str(value), updates=state.get("updates"),
        )

    def finish_crashed(self, err: BaseException) -> dict:
        """``summary.json`` for a run that an exception ended: no final evaluation; ``error`` is its first line."""
        frames = int(self.state["frames"]) if self.state else 0
        return self._write_summary(
            frames, eval_return_mean=None, eval_return_std=None, eval_episodes=0, eval_returns=[], solved=False,
            diverged=False, crashed=True, crashed_at_frames=frames, error=error_line(err),
            updates=self.state.get("updates") if self.state else None,
        )

    def finish(self, frames: int, eval_returns: torch.Tensor, solved: bool | None = None, **extra: Any) -> dict:
        """Write summary.json. ``solved`` defaults to: mean eval return >= env.solved_return."""
        returns = eval_returns.double()
        solved_return = self.cfg.env.solved_return
        if solved is None:
            solved = solved_return is not None and bool(returns.mean() >= solved_return)
        return self._write_summary(
            frames,
            eval_return_mean=float(returns.mean()),
            eval_return_std=float(returns.std(unbiased=False)),
            eval_episodes=int(returns.numel()),
            eval_returns=[float(r) for r in returns],
            solved_return=None if solved_return is None else float(solved_return),
            solved=bool(solved),
            diverged=False,
            **extra,
        )

    def _write_summary(self, frames: int, **fields: Any) -> dict:
        """``summary.json``: what identifies the run, then ``fields``; gives the logger its final metrics and closes it."""
        summary = {
            "algo": self.cfg.algo.name,
            "env": self.cfg.env.name,
            "seed": int(self.cfg.seed),
            "frames": int(frames),
            "wall_seconds": round(self.wall_seconds(), 3),
            "run_dir": str(self.dir),
            **fields,
        }
        atomic_write_text(self.dir / SUMMARY_FILE, json.dumps(summary, indent=2) + "\n")
        metrics = {f"hparams/{name}": float(summary[name]) for name in HPARAMS_METRICS if summary.get(name) is not None}
        self.logger.final(self.cfg, self.dir, metrics, int(frames))
        self.logger.close()
        return summary
