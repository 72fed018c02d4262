"""What every algorithm shares: seeding, the run directory, TensorBoard, progress,
greedy evaluation, checkpoints and ``summary.json``.

An algorithm module builds its env, modules and loss from TorchRL parts, then hands this
module the bookkeeping: ``Run`` owns the run directory and everything written into it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import random
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.checkpoint import Checkpoint, GlobalRNGState, RunCheckpointer, StopOnSignal
from torchrl.envs import EnvBase, ExplorationType, set_exploration_type

from deeprl.checkpoints import DIGESTS, FREE_SPACE, NoSpace, add_file_digests, is_disk_full, newest_verified, remove_stale_staging
from deeprl.config import CONFIG_FILE, ConfigError, error_line, resolve_device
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
    in_use,
    stopped_before_first_checkpoint,
)
from deeprl.envs import ENVS, env_kwargs, make_env, share_observation_statistics
from deeprl.loggers import RunLogger, open_logger
from deeprl.signals import Signalled, signalled_in

# the final metrics every logger gets (TensorBoard: in its HParams dashboard)
HPARAMS_METRICS = ("eval_return_mean", "solve_seconds", "solve_frames", "frames", "wall_seconds")


def seed_everything(seed: int) -> None:
    """One seed for Python's, NumPy's and torch's generators (envs are seeded by make_env)."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)


def make_adam(params, lr: float, eps: float = 1e-8) -> torch.optim.Adam:
    """Adam with the fused update (one kernel for all parameters, on CPU as on CUDA): the same
    update as the per-tensor loop up to rounding, ~0.2 ms less per gradient step for the small
    networks here, where a PPO or DQN step is only 2-3 ms."""
    return torch.optim.Adam(params, lr=lr, eps=eps, fused=True)


def atomic_write_text(path: Path, text: str) -> None:
    """Write via a temporary file and rename, so a killed run never leaves half a file (nor, on a full
    disk, the temporary one)."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


class Progress:
    """A tqdm bar over frames on a terminal; plain periodic lines otherwise (CI logs). The periodic
    lines also go to ``log`` (the run's ``train.log``) whatever the mode."""

    def __init__(self, mode: str, total: int, initial: int = 0, every_seconds: float = 10.0, log=None):
        if mode == "auto":
            mode = "bar" if sys.stderr.isatty() else "lines"
        self.mode, self.total, self.frames, self.log = mode, total, initial, log
        self.every, self.last_print = every_seconds, 0.0
        self.bar = None
        if mode == "bar":
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=initial, unit="frame", unit_scale=True, dynamic_ncols=True)

    def update(self, frames: int, **stats: float) -> None:
        shown = {k: (f"{v:.1f}" if isinstance(v, float) else v) for k, v in stats.items() if v is not None}
        if self.bar is not None:
            self.bar.update(frames - self.frames)
            self.bar.set_postfix(shown, refresh=False)
        now = time.monotonic()
        if now - self.last_print >= self.every or frames >= self.total:
            self.last_print = now
            line = f"[{frames}/{self.total} frames] " + " ".join(f"{k}={v}" for k, v in shown.items())
            if self.mode == "lines":
                print(line, flush=True)  # with stdout teed to the log, this writes both
            elif self.log is not None:
                self.log.write(line + "\n")
                self.log.flush()
        self.frames = frames

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def episode_stats(data: TensorDictBase) -> tuple[torch.Tensor, torch.Tensor]:
    """Returns and lengths of the episodes that ended (terminated or truncated) in ``data``."""
    done = data["next", "done"].squeeze(-1)
    returns = data["next", "episode_reward"].squeeze(-1)[done]
    lengths = data["next", "step_count"].squeeze(-1)[done]
    return returns, lengths


@torch.no_grad()
def evaluate_policy(env: EnvBase, policy, max_steps: int, first_episode: bool = False):
    """Greedy returns of the first episode of each of ``env``'s batched copies.

    One copy per evaluation episode, all stepped together: ``episodes`` episodes cost one
    rollout of at most ``max_steps`` steps. Exploration modules are off (deterministic mode).
    With ``first_episode``, also returns copy 0's observations over its episode ``[T + 1, ...]``
    (from the reset to the last step), for a video.
    """
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        rollout = env.rollout(max_steps, policy, break_when_any_done=False, break_when_all_done=True)
    done = rollout["next", "done"].squeeze(-1)  # [episodes, T]
    reward = rollout["next", "reward"].squeeze(-1)
    # Count rewards up to and including each copy's first done; copies that never finish within
    # max_steps contribute what they collected.
    before_first_done = (done.cumsum(-1) - done.long()) == 0
    returns = (reward * before_first_done).sum(-1)
    if not first_episode:
        return returns
    steps = int(before_first_done[0].sum())
    obs = torch.cat([rollout["observation"][0, :steps], rollout["next", "observation"][0, steps - 1:steps]])
    return returns, obs


def training_env(cfg: DictConfig, num_envs: int | None = None, seed: int | None = None) -> EnvBase:
    """The training env: ``num_envs`` copies (default ``env.num_envs``), copy ``i`` seeded ``seed + i``
    (default ``cfg.seed``): a collection worker builds its share of the copies with this."""
    return make_env(cfg.env.name, num_envs or cfg.env.num_envs, resolve_device(cfg.device),
                    seed=cfg.seed if seed is None else seed, **env_kwargs(cfg.env))


def seeded_envs(cfg: DictConfig, make_train_env=None) -> tuple[EnvBase, EnvBase]:
    """Seed everything from ``cfg.seed``; the training env (``make_train_env(cfg)``, default
    :func:`training_env`) and a separate evaluation env (one copy per evaluation episode, seeded
    away from the training env's seeds)."""
    seed_everything(cfg.seed)
    env = (make_train_env or training_env)(cfg)
    eval_env = make_env(cfg.env.name, cfg.eval.episodes, resolve_device(cfg.device), seed=cfg.seed + cfg.eval.seed_offset,
                        **evaluation_env_kwargs(cfg.env))
    share_observation_statistics(env, eval_env)  # a normalising env's running statistics, frozen in eval_env
    return env, eval_env


def evaluation_env_kwargs(env_cfg) -> dict:
    """The env parameters of an evaluation env (here and in ``deeprl.evaluate``): whole episodes and
    the task's own rewards, whatever the training env changes for the learner."""
    params = env_kwargs(env_cfg)
    if "life_loss_terminal" in params:  # a lost life ends an episode in training only
        params["life_loss_terminal"] = False
    if "reward_scale" in params:  # the learner's reward scale; returns stay in the task's units
        params["reward_scale"] = 1.0
    if "parallel" in params:  # evaluation copies step in the run's process (one per episode: many processes else)
        params["parallel"] = False
    return params


def whole_batches(frames: int, frames_per_batch: int) -> int:
    """``frames`` rounded up to whole collector batches (0 if negative)."""
    return -(-max(frames, 0) // frames_per_batch) * frames_per_batch


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the run finished its batch, saved a checkpoint and stopped."""

    def __init__(self, signal_name: str, frames: int, run_dir: Path):
        super().__init__(f"interrupted at {frames} frames; resume with: python -m deeprl.train resume={run_dir}")
        self.signal_name, self.frames = signal_name, frames


class StopAtBatchEnd(StopOnSignal):
    """TorchRL's StopOnSignal (the first SIGINT or SIGTERM asks the loop to stop at its batch's end,
    with a checkpoint), whose second signal raises :class:`deeprl.signals.Signalled` instead of a
    ``KeyboardInterrupt``, so that the CLI says it in one line."""

    def __call__(self, signal_number: int, frame: Any) -> None:
        if self.requested:
            raise Signalled(signal.Signals(signal_number).name, twice=True)
        super().__call__(signal_number, frame)


class WorkerDied(RuntimeError):
    """A collection worker process is gone (``collector.workers``); the run stops, its last
    checkpoint as it was."""


class Diverged(RuntimeError):
    """A loss or gradient norm became non-finite; the run stopped and ``summary.json`` says so."""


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


class Evaluator:
    """Greedy evaluation during and at the end of a deep agent's training.

    Every ``eval.interval_frames`` frames: ``eval.episodes`` deterministic episodes on the
    separate eval env, logged as ``eval/episode_return``. "Solved" is a mean return of at
    least ``env.solved_return``, or, on a course MDP (``mdp``), a greedy policy that is optimal
    in every state (``eval/optimal_action_fraction``, ``eval/return_gap``, from the ``scorer`` the
    loop gives it). The first confirmed solve's wall-clock and frames are kept (``solve_seconds``,
    ``solve_frames``; :meth:`maybe_evaluate` says how a solve is confirmed), and so is the time
    spent evaluating (``eval_seconds``): the benchmark's time-to-solve comes from them.
    """

    def __init__(self, cfg: DictConfig, run: "Run", eval_env: EnvBase, policy, state: dict, device="cpu",
                 scorer=None, video: bool = True):
        self.cfg, self.run, self.env, self.policy, self.state, self.device = cfg, run, eval_env, policy, state, device
        self.scorer = scorer  # scorer(run, policy, frames, device) -> {optimal_action_fraction, ...}: logs and returns
        for key, value in (("eval_seconds", 0.0), ("solve_seconds", None), ("solve_frames", None)):
            state.setdefault(key, value)
        interval = cfg.eval.interval_frames
        self.next = (state["frames"] // interval + 1) * interval
        if run.resuming and state["solve_frames"] is not None and state["frames"] < cfg.total_frames:
            print(f"deeprl: this run first solved at {state['solve_frames']} frames; it trains on to "
                  f"total_frames={cfg.total_frames} (stop-on-solve acts on the first solve only)", flush=True)
        # Videos of an evaluation episode: at the end, and every eval.video_every evaluations.
        self.frame = ENVS[cfg.env.name].frame_function(cfg.env, eval_env) if cfg.eval.video and video else None
        self.evaluations = 0
        self.max_steps = int(cfg.env.get("max_episode_steps", 10_000))
        self.last: float | None = None

    def _score(self, frames: int, video: bool = False) -> tuple[torch.Tensor, dict, bool]:
        video = video and self.frame is not None
        returns = evaluate_policy(self.env, self.policy, self.max_steps, first_episode=video)
        if video:
            returns, obs = returns
            obs = obs[:: -(-len(obs) // 150)].cpu()  # at most 150 frames drawn
            self.run.log_video("eval/video", [self.frame(o) for o in obs], frames)
        self.run.log({"eval/episode_return": returns.mean()}, frames)
        if self.scorer is None:
            solved_return = self.cfg.env.solved_return
            return returns, {}, solved_return is not None and bool(returns.mean() >= solved_return)
        course = self.scorer(self.run, self.policy, frames, self.device)
        return returns, course, course["optimal_action_fraction"] == 1.0

    def maybe_evaluate(self, frames: int) -> bool:
        """Evaluate if an interval has passed (logs ``eval/*``, records and prints the run's first
        confirmed solve); True when training should stop: this evaluation is the run's first solve,
        confirmed, and ``eval.stop_on_solve`` is on.

        A solve is confirmed by a second evaluation on fresh episodes, at once: the first evaluation
        to pass is selected on its noise (20 episodes of a policy that solves on average half the time
        pass about half the time), so a run stopped there can score below the bar on its final fresh
        episodes. Both must pass; ``unconfirmed_solves`` counts the first ones that did not hold up.
        A course MDP's solve (the greedy policy is optimal in every state) is exact and needs none."""
        if frames < self.next:
            return False
        self.next += self.cfg.eval.interval_frames
        self.evaluations += 1
        start = time.monotonic()
        every = self.cfg.eval.video_every
        returns, _, solved = self._score(frames, video=every > 0 and self.evaluations % every == 0)
        self.last = returns.mean().item()
        if solved and self.state["solve_frames"] is None and self.scorer is None:
            confirming, _, solved = self._score(frames)
            if not solved:
                self.state["unconfirmed_solves"] = self.state.get("unconfirmed_solves", 0) + 1
                print(f"deeprl: an evaluation at {frames} frames reached the solved return ({self.last:.2f}); "
                      f"a second one on fresh episodes did not ({confirming.mean().item():.2f}): training goes on", flush=True)
            self.last = confirming.mean().item()
        self.state["eval_seconds"] += time.monotonic() - start
        if not solved or self.state["solve_frames"] is not None:
            return False  # stop-on-solve acts on a run's first solve only: a resumed solved run trains on
        self.state["solve_seconds"] = round(self.run.wall_seconds(), 3)
        self.state["solve_frames"] = frames
        self.state["solve_eval_seconds"] = round(self.state["eval_seconds"], 3)
        print(f"deeprl: solved at {frames} frames, confirmed on fresh episodes (eval return {self.last:.2f})", flush=True)
        return bool(self.cfg.eval.stop_on_solve)

    def finish(self, frames: int, stopped_on_solve: bool, **extra: Any) -> dict:
        """The final evaluation on fresh episodes, and ``summary.json``."""
        returns, course, solved = self._score(frames, video=True)
        if self.scorer is not None:
            print(f"greedy policy: optimal in {100 * course['optimal_action_fraction']:.0f}% of states; "
                  f"return gap to value iteration {course['return_gap']}")
        timing = {k: self.state.get(k) for k in ("solve_seconds", "solve_frames", "solve_eval_seconds")}
        timing["unconfirmed_solves"] = self.state.get("unconfirmed_solves", 0)
        return self.run.finish(
            frames, returns, solved=solved if self.scorer is not None else None,
            updates=self.state["updates"], episodes=self.state["episodes"], stopped_on_solve=stopped_on_solve,
            eval_seconds=round(self.state["eval_seconds"], 3), **timing, **course, **extra,
        )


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


class _SaveFilledPart:
    """A TorchRL storage save hook: of a storage not yet full, write only the filled part. (TorchRL's
    ``TensorStorageCheckpointer`` writes the whole preallocated capacity: a 20k-frame Catch run
    saved 100k transitions, 48 MB per checkpoint.) TorchRL sets ``shift`` (the filled length)
    and ``is_full`` before each save."""

    def __init__(self):
        self.shift, self.is_full = 0, True

    def __call__(self, data: TensorDictBase, path=None) -> TensorDictBase:
        return data if self.is_full else data[: self.shift]


class _LoadIntoCapacity:
    """The load hook that undoes :class:`_SaveFilledPart`: the saved transitions first, zeros to the
    storage's capacity after them (the storage's saved length says how many are real)."""

    def __init__(self, capacity: int):
        self.capacity = capacity

    def __call__(self, data: TensorDictBase, out: TensorDictBase | None = None) -> TensorDictBase:
        if data.shape[0] == self.capacity:
            return data
        if out is None:
            out = torch.zeros_like(data[:1]).expand(self.capacity).clone()
        out[: data.shape[0]] = data
        return out


def save_filled_part_only(storage) -> None:
    """Make a replay buffer's storage checkpoint only the transitions it holds."""
    storage.register_save_hook(_SaveFilledPart())
    storage.register_load_hook(_LoadIntoCapacity(storage.max_size))


def lock_run_dir(run_dir: Path):
    """Hold ``run_dir/run.lock`` for this process, or raise ConfigError naming the process that holds
    it. An flock: the kernel drops it when its process dies, even by SIGKILL, so a killed run's
    successor (``resume=``) takes the directory over without a stale lock to remove."""
    import fcntl  # POSIX; deeprl's runs are on Linux and macOS

    existed = (run_dir / LOCK_FILE).exists()
    handle = open(run_dir / LOCK_FILE, "a+", encoding="utf-8")
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        handle.seek(0)
        holder = handle.read().strip() or "another process"
        handle.close()
        raise in_use(run_dir, holder) from None
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"process {os.getpid()}\n")
        handle.flush()
    except OSError:  # a full disk: no lock file of ours is left behind
        with contextlib.suppress(OSError):
            handle.close()
        if not existed:
            (run_dir / LOCK_FILE).unlink(missing_ok=True)
        raise
    return handle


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
        self.checkpointer = RunCheckpointer(
            checkpoint,
            directory=ckpt_dir,
            interval=cfg.interval_frames,
            keep_last=cfg.keep_last,
            optional=("replay_buffer", DIGESTS, FREE_SPACE),  # a checkpoint from before them still resumes
            resume_path=newest_verified(ckpt_dir, "resume", reject=True, load_unverified=self.trust.unverified)
            if self.resuming else None,
        )
        if self.resuming:
            self.checkpointer.restore()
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

