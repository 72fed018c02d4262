"""A training session's bookkeeping, shared by the loops and the tabular TD learners: the frames left
in whole collector batches, the progress line, the episodes, divergence, evaluation and checkpoints
at each batch's end."""

from __future__ import annotations

import math
import sys
import time
from typing import Mapping

import torch
from omegaconf import DictConfig
from tensordict import TensorDictBase
from torchrl.envs import EnvBase

from deeprl.run.directory import Diverged, Interrupted, Run
from deeprl.run.evaluator import Evaluator, episode_stats


class Progress:
    """A tqdm bar over frames on a terminal; plain periodic lines otherwise (CI logs). The periodic
    lines also go to ``log`` (the run's ``train.log``) whatever the mode."""

    def __init__(self, mode: str, total: int, initial: int = 0, every_seconds: float = 10.0, log=None,
                 unit: str = "frame"):
        if mode == "auto":
            mode = "bar" if sys.stderr.isatty() else "lines"
        self.mode, self.total, self.frames, self.log, self.unit = mode, total, initial, log, unit
        self.every, self.last_print = every_seconds, 0.0
        self.bar = None
        if mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit=unit, unit_scale=True, dynamic_ncols=True)

    def update(self, frames: int, **stats: float) -> None:
        shown = {k: (f"{v:.1f}" if isinstance(v, float) else v) for k, v in stats.items() if v is not None}
        if self.bar is not None:
            self.bar.update(frames - self.frames)
            self.bar.set_postfix(shown, refresh=False)
        now = time.monotonic()
        if now - self.last_print >= self.every or frames >= self.total:
            self.last_print = now
            line = f"[{frames}/{self.total} {self.unit}s] " + " ".join(f"{k}={v}" for k, v in shown.items())
            if self.mode == "lines":
                print(line, flush=True)  # with stdout teed to the log, this writes both
            elif self.log is not None:
                self.log.write(line + "\n")
                self.log.flush()
        self.frames = frames

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def whole_batches(frames: int, frames_per_batch: int) -> int:
    """``frames`` rounded up to whole collector batches (0 if negative)."""
    return -(-max(frames, 0) // frames_per_batch) * frames_per_batch


# What Session.log_batch watches for NaN and infinities: every loss term and the gradient norm.
DIVERGENCE_WATCHED = ("loss/", "train/grad_norm")


class Session:
    """One training session's bookkeeping, shared by the loops and the tabular TD learners, opened
    with :meth:`open` after ``run.register_and_restore`` restored ``state``: it counts the frames
    left in whole collector batches (``remaining``) with their progress line, and the episodes."""

    @classmethod
    def open(cls, cfg: DictConfig, run: "Run", env: EnvBase, state: dict, evaluator: "Evaluator",
             frames_per_batch: int | None = None) -> "Session":
        """Reseed ``env`` when resuming (fresh episodes, not a replay of the first ones; collection
        workers take ``env_seed`` too), open the run's logger at the restored frame, and start counting."""
        env_seed = cfg.seed + state["frames"] if run.resuming else cfg.seed
        if run.resuming:
            env.set_seed(env_seed)
        run.open_logger(state["frames"])
        return cls(cfg, run, state, evaluator, env_seed, frames_per_batch)

    def __init__(self, cfg: DictConfig, run: "Run", state: dict, evaluator: "Evaluator", env_seed: int,
                 frames_per_batch: int | None = None):
        self.run, self.state, self.evaluator, self.env_seed = run, state, evaluator, env_seed
        self.remaining = whole_batches(cfg.total_frames - state["frames"], frames_per_batch or cfg.algo.frames_per_batch)
        self.progress = Progress(cfg.progress, state["frames"] + self.remaining, initial=state["frames"], log=run.log_file)
        self.start, self.frames, self.last_return, self.fps = time.monotonic(), 0, None, None

    def collected(self, data: TensorDictBase) -> int:
        """Count a collected batch; returns its frames."""
        n = data.numel()
        self.state["frames"] += n
        self.frames += n
        return n

    def count_batch_episodes(self, data: TensorDictBase, updated: bool = True) -> dict:
        """The batch's finished episodes (one sync per batch) and the training frames/s: frames per
        second since the last batch without gradient steps (``updated`` False: a warm-up batch,
        which runs at the env's speed and would flatten the curve), logged from the first batch
        with updates on."""
        return self.count_episodes(*episode_stats(data), updated=updated)

    def count_episodes(self, returns: torch.Tensor, lengths: torch.Tensor, updated: bool = True) -> dict:
        """:meth:`count_batch_episodes` of episodes gathered by the caller (their returns and lengths)."""
        self.state["episodes"] += returns.numel()
        if returns.numel():
            self.last_return = returns.float().mean().item()
        if updated:
            self.fps = self.frames / max(time.monotonic() - self.start, 1e-9)
        else:
            self.start, self.frames, self.fps = time.monotonic(), 0, None
        return {
            "train/episode_return": self.last_return if returns.numel() else None,
            "train/episode_length": lengths.float().mean() if lengths.numel() else None,
            "train/fps": self.fps,
        }

    def log_batch(self, scalars: Mapping[str, float | torch.Tensor | None]) -> None:
        """Log the batch's scalars; on the first non-finite loss or gradient norm, stop the run:
        ``summary.json`` records the divergence and :class:`Diverged` is raised before the batch's
        checkpoint, so the checkpoints on disk are the ones from before it."""
        logged = self.run.log(scalars, self.state["frames"])
        for tag, value in logged.items():
            if tag.startswith(DIVERGENCE_WATCHED) and not math.isfinite(value):
                self.stop_diverged(tag, value)

    def stop_diverged(self, quantity: str, value: float) -> None:
        """Record the divergence in ``summary.json`` and raise :class:`Diverged` (no checkpoint)."""
        self.progress.close()
        self.run.finish_diverged(self.state, quantity, value)
        raise Diverged(f"diverged: {quantity} is {value} at {self.state['frames']} frames; training stopped "
                       f"before this batch's checkpoint (summary.json: \"diverged\": true)")

    def end_batch(self) -> bool:
        """Evaluate if due, checkpoint, show progress; True when training should stop (solved).
        After a SIGINT or SIGTERM (``run.stop``), checkpoint now and raise :class:`Interrupted`."""
        frames = self.state["frames"]
        stop = self.evaluator.maybe_evaluate(frames)
        signalled = self.run.stop is not None and self.run.stop.requested
        self.run.save_checkpoint(self.state, force=signalled)
        self.progress.update(frames, ret=self.last_return, eval=self.evaluator.last, fps=self.fps)
        if signalled:
            self.progress.close()
            self.run.logger.flush()
            raise Interrupted(self.run.stop.signal_name, frames, self.run.dir)
        return stop

    def close(self, collector) -> None:
        self.progress.close()
        if collector is not None:
            collector.shutdown()
        self.run.save_checkpoint(self.state, force=True)
