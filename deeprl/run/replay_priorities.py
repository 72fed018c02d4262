"""Proportional prioritized replay (Schaul et al., 2016) as a TorchRL sampler, in torch.

What TorchRL lacks here: its ``PrioritizedSampler`` keeps the priorities in sum and min segment trees
of its C++ extension, and that extension does not load against torch 2.13 (``torchrl._torchrl``:
undefined symbol), so the sampler raises on construction. :class:`ProportionalSampler` is the same
rule on one tensor of priorities: a draw is O(N) (``torch.multinomial``) where the tree's is
O(log N), a fraction of a millisecond for the buffers here. It plugs into TorchRL's
``TensorDictReplayBuffer`` as a sampler does: the buffer tells it of new transitions
(``extend``), it draws indices with their importance weights (``sample``), the buffer hands it the
new priorities (``update_priority``; TorchRL's ``update_tensordict_priority`` serves only its own
sampler), and the buffer's checkpoint writes it (``dumps``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch
from tensordict import MemoryMappedTensor
from torchrl.data.replay_buffers import Sampler

# The entry of a sample where a prioritized update leaves each transition's new priority (the off-policy
# loop hands it to the buffer with the sample's "index").
PRIORITY = "td_error"


class ProportionalSampler(Sampler):
    """P(i) = p_i^alpha / sum_j p_j^alpha, p_i transition i's last priority plus ``eps`` (a new
    transition's is the largest seen so far, so it is replayed soon); each draw comes with its
    importance weight  w_i = (N P(i))^-beta / max_j (N P(j))^-beta = (p_i^alpha / min_j p_j^alpha)^-beta,
    as TorchRL's ``PrioritizedSampler`` gives it (``"priority_weight"``). Draws use torch's
    generator, which a run seeds and checkpoints."""

    def __init__(self, max_capacity: int, alpha: float, beta: float, eps: float = 1e-6):
        super().__init__()
        self.max_capacity, self.alpha, self.beta, self.eps = max_capacity, alpha, beta, eps
        self._empty()

    def _empty(self) -> None:
        self.scaled = torch.zeros(self.max_capacity, dtype=torch.float64)  # p_i^alpha per slot
        self.max_priority = 1.0  # the largest priority so far (before eps and alpha)

    def sample(self, storage, batch_size: int) -> tuple[torch.Tensor, dict]:
        filled = self.scaled[: len(storage)]
        if not len(filled):
            raise RuntimeError("ProportionalSampler: cannot sample from an empty replay buffer")
        index = torch.multinomial(filled, batch_size, replacement=True)
        weight = (filled[index] / filled.min()).pow(-self.beta)
        device = getattr(storage, "device", None)
        device = None if device in (None, "auto") else device
        return index.to(device), {"priority_weight": weight.to(torch.float32).to(device)}

    def extend(self, index) -> None:
        self.scaled[torch.as_tensor(index).reshape(-1).cpu()] = (self.max_priority + self.eps) ** self.alpha

    def add(self, index) -> None:
        self.extend(index)

    def update_priority(self, index, priority, *, storage=None) -> None:
        index = torch.as_tensor(index).reshape(-1).cpu()
        priority = torch.as_tensor(priority).detach().reshape(-1).to("cpu", torch.float64)
        self.max_priority = max(self.max_priority, float(priority.max()))
        self.scaled[index] = (priority + self.eps).pow(self.alpha)

    @property
    def default_priority(self) -> float:
        return self.max_priority

    def state_dict(self) -> dict[str, Any]:
        return {"alpha": self.alpha, "beta": self.beta, "eps": self.eps, "max_priority": self.max_priority,
                "scaled": self.scaled.clone()}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.alpha, self.beta, self.eps = state_dict["alpha"], state_dict["beta"], state_dict["eps"]
        self.max_priority, self.scaled = state_dict["max_priority"], state_dict["scaled"].clone()

    def dumps(self, path) -> None:
        """The priorities as a raw tensor file and the rest as JSON (a checkpoint holds no pickle)."""
        path = Path(path)
        path.mkdir(parents=True, exist_ok=True)
        MemoryMappedTensor.from_tensor(self.scaled, filename=path / "priorities.memmap", existsok=True)
        meta = {"alpha": self.alpha, "beta": self.beta, "eps": self.eps, "max_priority": self.max_priority,
                "max_capacity": self.max_capacity}
        (path / "sampler.json").write_text(json.dumps(meta))

    def loads(self, path) -> None:
        path = Path(path)
        meta = json.loads((path / "sampler.json").read_text())
        if meta["max_capacity"] != self.max_capacity:
            raise RuntimeError(f"ProportionalSampler: saved for {meta['max_capacity']} transitions, "
                               f"this buffer holds {self.max_capacity}")
        self.alpha, self.beta, self.eps, self.max_priority = meta["alpha"], meta["beta"], meta["eps"], meta["max_priority"]
        saved = MemoryMappedTensor.from_filename(path / "priorities.memmap", dtype=torch.float64,
                                                 shape=(self.max_capacity,))
        self.scaled = saved.clone()

    def __repr__(self) -> str:
        return f"{type(self).__name__}(alpha={self.alpha}, beta={self.beta}, eps={self.eps})"
