"""One seed for every generator a run draws from: the bottom layer, beside the envs and the keys (the envs,
the loops and the run's bookkeeping all seed with it)."""

from __future__ import annotations

import random

import numpy as np
import torch


def seed_everything(seed: int) -> None:
    """One seed for Python's, NumPy's and torch's generators (envs are seeded by make_env)."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
