"""The run directory's lock: one process writes a run directory at a time."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from deeprl.config.files import (
    LOCK_FILE,
    in_use,
)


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
