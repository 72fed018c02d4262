"""A replay buffer's storage in a checkpoint: the transitions it holds, not its preallocated capacity
(what TorchRL's storage lacks: it saves the whole capacity)."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase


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
