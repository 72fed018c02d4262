"""Checkpoints that never load silently damaged: every file's size and SHA-256 recorded as it is
written, verified before it is read, and the newest checkpoint that verifies chosen on resume and
evaluation.

``torchrl.checkpoint`` writes each checkpoint into a staging directory and renames it into place,
and its manifest lists every component's files; what it lacks is their sizes and contents, so a
truncated tensor file or an emptied JSON loads (zeros, or a traceback). deeprl adds one component,
:data:`DIGESTS`, whose adapter runs after every other component is saved (components are saved in
name order) and records each file's size and SHA-256 inside the same staging directory: the digests
are published with the checkpoint, atomically, or not at all.

A full disk is the other thing TorchRL's save can't report: tensors are written through memory
maps, and a page that finds no free block kills the process with SIGBUS. :data:`FREE_SPACE` is
the component saved first; it estimates what the others will write and raises :class:`NoSpace`
before any tensor is written (TorchRL's save then removes its staging directory).

A checkpoint directory may come from someone else, so what loads is only what the digests list,
from inside the checkpoint, and nothing in it runs code: its tensors are raw memory-mapped files,
its metadata JSON, and the one pickle TorchRL writes (a replay buffer's ``prefetch.pkl``, plain
dicts and tuples) must unpickle without importing anything. TorchRL's replay-buffer load unpickles
with ``allow_pickle=True`` and tensordict's default only warns, so the refusal comes first, from
the rule every loader of deeprl follows (:mod:`deeprl.untrusted`).
"""

from __future__ import annotations

import errno
import json
import shutil
from pathlib import Path
from typing import Any, Collection, Mapping

import torch
from torchrl.checkpoint import Checkpoint, CheckpointAdapter, CheckpointError

from deeprl.config import ConfigError, error_line
from deeprl.config.files import CHECKPOINT_DIR, UNVERIFIED_FLAG
from deeprl.untrusted import DIGEST_FILE, NO_DIGESTS, checkpoint_failure, file_digests

DIGESTS = "zz_file_digests"  # sorts after every other component name, so it is saved last
FREE_SPACE = "00_free_space"  # sorts before every other component name, so it is checked first
PREFIX = "checkpoint"  # TorchRL's rotation names: checkpoint-<step>
REJECTED = "rejected-"  # a checkpoint that failed verification on resume is renamed out of the rotation


class FileDigests(CheckpointAdapter):
    """Saves the size and SHA-256 of every file the other components wrote (their directories are
    siblings of this one in the staging directory); restores nothing."""

    adapter_id = "deeprl.file_digests"

    def save(self, component: Any, path: Path, *, args: tuple, kwargs: Mapping[str, Any]) -> None:
        digests = file_digests(path.parent, skip=path)
        path.mkdir(parents=True, exist_ok=True)
        (path / DIGEST_FILE).write_text(json.dumps(digests, indent=1) + "\n")

    def load(self, component: Any, path: Path, **kwargs: Any) -> None:
        return None


def add_file_digests(checkpoint: Checkpoint) -> Checkpoint:
    """Register the digests and free-space components on ``checkpoint`` (before its first save)."""
    checkpoint.register(FREE_SPACE, checkpoint, adapter=FreeSpaceCheck())
    return checkpoint.register(DIGESTS, {}, adapter=FileDigests())


class NoSpace(OSError):
    """The filesystem of run directory ``run_dir`` is full. A checkpoint that did not fit
    (``what`` "checkpoint") published nothing of itself; whatever else found the disk full (the
    logger's events, a figure) stops the run the same way: the checkpoints before it are intact and
    the run resumes once there is room. ``started`` False: the run had not begun, nothing is kept."""

    def __init__(self, run_dir: Path, needed: int | None = None, free: int | None = None, what: str = "checkpoint",
                 started: bool = True):
        where = run_dir / CHECKPOINT_DIR if what == "checkpoint" else run_dir
        sizes = "" if needed is None else f" (a checkpoint needs about {needed / 1e6:.1f} MB, {free / 1e6:.1f} MB are free)"
        then = (f"the checkpoints before it are intact; free some space, then resume with: "
                f"python -m deeprl.train resume={run_dir}") if started else "nothing was kept; free some space, then run again"
        super().__init__(errno.ENOSPC, f"{what}: no space left on {where}{sizes}; {then}")

    def __str__(self) -> str:
        return self.strerror


def is_disk_full(err: BaseException) -> bool:
    return isinstance(err, OSError) and err.errno in (errno.ENOSPC, errno.EDQUOT)


BLOCK = 4096  # each tensor is a file of its own: it takes whole filesystem blocks
SMALL_FILES = 1 << 17  # JSON, schemas, the manifest and the digests (~40 kB for DQN), with room to spare


def _tensor_bytes(value: Any, rows: int = 1) -> int:
    """The blocks that ``value``'s tensors take as files, each tensor ``rows`` times as long."""
    if isinstance(value, torch.Tensor):
        return -(-value.numel() * value.element_size() * rows // BLOCK) * BLOCK
    if isinstance(value, Mapping):
        return sum(_tensor_bytes(v, rows) for v in value.values())
    if isinstance(value, (list, tuple)):
        return sum(_tensor_bytes(v, rows) for v in value)
    return 0


def checkpoint_bytes(components: Mapping[str, Any]) -> int:
    """About how many bytes a save of ``components`` writes: each state dict's tensors, and the
    filled part of each replay buffer (what deeprl's save hook writes)."""
    total = SMALL_FILES
    for value in components.values():
        storage = getattr(value, "storage", None)
        if storage is not None and hasattr(storage, "max_size"):  # a TorchRL replay buffer
            if len(storage):
                total += _tensor_bytes(dict(storage[0:1].items(True, True)), rows=len(storage))
        elif hasattr(value, "state_dict") and not isinstance(value, Checkpoint):
            total += _tensor_bytes(value.state_dict())
    return total


class FreeSpaceCheck(CheckpointAdapter):
    """Raises :class:`NoSpace` when the filesystem of the staging directory has less room than the
    checkpoint's other components will take; writes nothing itself."""

    adapter_id = "deeprl.free_space"

    def save(self, component: Checkpoint, path: Path, *, args: tuple, kwargs: Mapping[str, Any]) -> None:
        stage = path.parent.parent
        needed = checkpoint_bytes(component.components)
        free = shutil.disk_usage(stage).free
        if free < needed:
            raise NoSpace(stage.parent.parent, needed, free)

    def load(self, component: Any, path: Path, **kwargs: Any) -> None:
        return None


def verification_failure(path: Path, load_unverified: bool = False, required: Collection[str] = ()) -> str | None:
    """Why checkpoint ``path`` must not be loaded, or None: the rule of every loader
    (:func:`deeprl.untrusted.checkpoint_failure`), and a manifest that names each component in
    ``required`` (what the caller loads)."""
    return checkpoint_failure(path, DIGESTS, load_unverified) or _missing_component(path, required)


def _missing_component(path: Path, required: Collection[str]) -> str | None:
    missing = sorted(set(required) - set(Checkpoint.manifest(path)["components"])) if required else []
    return f"the manifest has no component {missing[0]!r}, which this run loads (it was removed)" if missing else None


def unloadable(path: Path, key: str, err: CheckpointError) -> ConfigError:
    """TorchRL's refusal to load a verified checkpoint (a component of another shape, say), as one
    line for ``key``."""
    return ConfigError(f"{key}: {path.name} does not hold what this run loads ({error_line(err)})")


def load_verified(checkpoint: Checkpoint, path: Path, key: str, **kwargs: Any) -> Any:
    """``checkpoint.load(path, **kwargs)`` of the verified checkpoint ``path``, its refusal one line (:func:`unloadable`)."""
    try:
        return checkpoint.load(path, **kwargs)
    except CheckpointError as err:
        raise unloadable(path, key, err) from None


def newest_verified(directory: Path, key: str, reject: bool = False, load_unverified: bool = False,
                    required: Collection[str] = (), known: dict | None = None, quiet: bool = False) -> Path:
    """The newest checkpoint under ``directory`` that verifies (:func:`verification_failure`, with the
    components ``required``). Each newer one that does not is named in one line (and with ``reject``,
    renamed ``rejected-checkpoint-...`` so that the rotation leaves it alone); when none verifies, a
    ConfigError for ``key`` (resume, run_dir) naming each one. ``load_unverified`` (the user's
    ``--load-unverified``) lets one without digests load, with a note. ``known``: a dict the caller
    keeps between calls, so that a checkpoint is hashed once (a resume checks before it writes anything,
    then again as it restores); ``quiet``: a check only, nothing printed or renamed."""
    known = {} if known is None else known
    candidates = sorted(directory.glob(f"{PREFIX}-*"), key=lambda p: p.name, reverse=True)
    failed = []
    for path in candidates:
        if (path, load_unverified) not in known:
            known[path, load_unverified] = checkpoint_failure(path, DIGESTS, load_unverified)
        failure = known[path, load_unverified] or _missing_component(path, required)
        if failure is None and quiet:
            return path
        if failure is None and load_unverified and DIGESTS not in Checkpoint.manifest(path)["components"]:
            print(f"deeprl: note: {path.name} has {NO_DIGESTS}; loading it unverified ({UNVERIFIED_FLAG})", flush=True)
        if failure is None:
            for bad, why in failed:  # renamed only once a fallback is found: a refused resume changes nothing
                note = f"; renamed {REJECTED}{bad.name}" if reject else ""
                print(f"deeprl: skipped {bad.name}: {why}{note}", flush=True)
                if reject:
                    bad.rename(bad.with_name(REJECTED + bad.name))
            return path
        failed.append((path, failure))
    reasons = [f"{path.name}: {why}" for path, why in failed]
    if not candidates:
        raise ConfigError(f"{key}: no checkpoint under {directory} yet (the run stopped before its first save)")
    hint = (f"; load one without digests only if you trust it: {UNVERIFIED_FLAG}"
            if any(why == NO_DIGESTS for _, why in failed) else "")
    raise ConfigError(f"{key}: no checkpoint under {directory} verifies ({'; '.join(reasons)}){hint}")


# What TorchRL's save and pruning leave next to the rotation while they work: a checkpoint staged in
# ``.<name>.stage-<uuid>`` (and archived in ``.<name>.archive-<uuid>``) is renamed into place when
# complete; a pruned one is renamed ``.<name>.delete-<uuid>`` and then removed.
IN_PROGRESS = (".stage-", ".archive-", ".delete-")


def remove_stale_staging(directory: Path) -> list[Path]:
    """Remove what killed saves and prunings left (:data:`IN_PROGRESS`): one still there was never
    published, or was already out of the rotation. Call only while holding the run directory
    (``run.lock``)."""
    stale = sorted(p for p in directory.glob(f".{PREFIX}-*") if any(mark in p.name for mark in IN_PROGRESS))
    for path in stale:
        shutil.rmtree(path) if path.is_dir() and not path.is_symlink() else path.unlink()
    return stale


__all__ = ["DIGESTS", "FREE_SPACE", "FileDigests", "FreeSpaceCheck", "NoSpace", "checkpoint_bytes",
           "add_file_digests", "is_disk_full", "load_verified", "newest_verified", "remove_stale_staging", "unloadable",
           "verification_failure"]
