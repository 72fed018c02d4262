"""One seed for every generator a run draws from."""

from __future__ import annotations

import random

import numpy as np
import torch


def seed_everything(seed: int) -> None:
    """One seed for Python's, NumPy's and torch's generators (envs are seeded by make_env)."""
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
