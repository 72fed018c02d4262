"""Where a run computes: the torch device, the intra-op thread count, the collector's policy
acceleration (``compile``, ``cudagraphs``), and which interface a Ray instance started for the run
listens on."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import torch
    from omegaconf import DictConfig


def policy_acceleration(cfg: DictConfig) -> dict:
    """The collector's ``compile_policy`` / ``cudagraph_policy`` from the ``compile`` and
    ``cudagraphs`` switches (both off by default: on 2 CPU cores compiling the small policies costs
    more than it saves)."""
    return {"compile_policy": True if cfg.compile else None, "cudagraph_policy": True if cfg.cudagraphs else None}


def resolve_device(name: str) -> torch.device:
    import torch

    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


def resolve_threads(threads: int | str) -> int:
    """Torch's intra-op threads for one run. ``auto`` is 1: the networks here are small, and on 2 cores
    a second busy process beside a 2-thread run makes both several times slower (OpenMP's spinning
    threads oversubscribe the cores), while a second thread for a run alone gained at most a quarter
    (docs/training.md, "Threads")."""
    return 1 if threads == "auto" else int(threads)


def apply_threads(threads: int | str) -> int:
    """Set torch's intra-op thread count (before the run does any torch work); returns it."""
    import torch

    n = resolve_threads(threads)
    torch.set_num_threads(n)
    return n


# Ray reads this once, when it is imported: "0" makes the node's address the loopback one, so that an
# instance started here (ray.address null) listens on 127.0.0.1 only. Ray 2.61's servers bind to the
# node's address; its default on Linux is the primary interface, for clusters, and then every
# server (GCS, raylet, workers) is reachable from the network.
LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


def keep_local_ray_local(cfg) -> None:
    """Before torchrl (which imports Ray) is imported: a run that starts its own Ray instance keeps
    it on 127.0.0.1 (:data:`LOCAL_ONLY`), unless the environment says otherwise."""
    if cfg.collector.backend == "ray" and cfg.ray.address is None:
        os.environ.setdefault(LOCAL_ONLY, "0")
