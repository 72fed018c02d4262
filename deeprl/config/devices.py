"""Where a run computes: the torch device, the intra-op thread count, and the collector's policy
acceleration (``compile``, ``cudagraphs``)."""

from __future__ import annotations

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
    (README, "Threads")."""
    return 1 if threads == "auto" else int(threads)


def apply_threads(threads: int | str) -> int:
    """Set torch's intra-op thread count (before the run does any torch work); returns it."""
    import torch

    n = resolve_threads(threads)
    torch.set_num_threads(n)
    return n
