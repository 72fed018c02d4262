"""Networks that go wrong on purpose (NaN, a crash, a signal, a full disk), for the tests (importable as ``nan_networks``)."""

import torch
from torch import nn


class NaNAfter(nn.Module):
    """A linear network whose outputs turn NaN, and stay NaN, after ``calls`` training-mode forward
    passes (``calls=0``: NaN from the start)."""

    def __init__(self, obs_shape, num_outputs, calls: int = 40):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.calls, self.seen = calls, 0

    def forward(self, obs):
        out = self.layer(obs.float())
        self.seen += torch.is_grad_enabled()
        return out * float("nan") if self.seen > self.calls or self.calls == 0 else out


class RaisesAfter(nn.Module):
    """A linear network that raises a RuntimeError (a bug, not bad input) on its ``calls + 1``-th
    training-mode forward pass: a run that crashes mid-training."""

    def __init__(self, obs_shape, num_outputs, calls: int = 40):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.calls, self.seen = calls, 0

    def forward(self, obs):
        self.seen += torch.is_grad_enabled()
        if self.seen > self.calls:
            raise RuntimeError("a bug in the network\nits second line")
        return self.layer(obs.float())


class SignalsAfter(nn.Module):
    """A linear network that sends its own process ``signal`` ``times`` times on its ``calls + 1``-th
    training-mode forward pass (``calls=-1``: when it is built, before the run takes its directory;
    with ``run_dir``: on the first one after a checkpoint exists there, once: a ``signalled`` file
    beside the run directory says it was sent, so that its resume trains on): a SIGINT or SIGTERM
    that arrives at a chosen point of a run."""

    def __init__(self, obs_shape, num_outputs, calls: int = 40, signal: str = "SIGTERM", times: int = 1,
                 run_dir: str = ""):
        import os
        import signal as signals

        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.calls, self.seen, self.times, self.run_dir, self.sent = calls, 0, times, run_dir, False
        self.send = lambda: os.kill(os.getpid(), getattr(signals, signal))
        if calls < 0:
            self.send()

    def forward(self, obs):
        from pathlib import Path

        self.seen += torch.is_grad_enabled()
        once = Path(self.run_dir).parent / "signalled"
        due = (any(Path(self.run_dir, "checkpoints").glob("checkpoint-*")) and not once.exists() if self.run_dir
               else self.seen == self.calls + 1)
        if torch.is_grad_enabled() and due and not self.sent:
            self.sent = True
            if self.run_dir:
                once.touch()
            for _ in range(self.times):
                self.send()
        return self.layer(obs.float())


class FillsDiskAfter(nn.Module):
    """A linear network that, on its first training-mode forward pass after a checkpoint exists in
    ``run_dir``, fills the filesystem of ``path`` with a file of zeros there: another program taking
    the disk during a run."""

    def __init__(self, obs_shape, num_outputs, run_dir: str = "", path: str = ""):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.run_dir, self.path, self.filled = run_dir, path, False

    def forward(self, obs):
        from pathlib import Path

        if torch.is_grad_enabled() and not self.filled and any(Path(self.run_dir, "checkpoints").glob("checkpoint-*")):
            fill(self.path)
            self.filled = True
        return self.layer(obs.float())


def fill(path) -> None:
    """Write zeros to ``path`` until its filesystem has no room left."""
    import errno

    with open(path, "ab", buffering=0) as handle:
        block = b"\0" * 65536
        try:
            while True:
                handle.write(block)
        except OSError as err:
            if err.errno != errno.ENOSPC:
                raise
        for size in (4096, 512, 1):  # the last pages too
            try:
                while True:
                    handle.write(b"\0" * size)
            except OSError:
                pass


def listening_sockets() -> dict[str, int]:
    """This machine's listening TCP sockets: ``address:port`` as /proc/net/tcp{,6} write them (hex),
    each with the process that holds it (0: not one of this user's)."""
    import os

    found = {}
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as handle:
            for line in handle.readlines()[1:]:
                fields = line.split()
                if fields[3] == "0A":  # LISTEN
                    found[fields[1]] = int(fields[9])  # its inode
    owners = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith("socket:["):
                    owners[int(target[8:-1])] = int(pid)
        except OSError:  # gone, or not ours to read
            continue
    return {address: owners.get(inode, 0) for address, inode in found.items()}


def descendants(pid: int) -> set[int]:
    """``pid`` and every process below it (its children, theirs, ...), from /proc/<pid>/stat."""
    import os

    parents = {}
    for entry in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{entry}/stat") as handle:
                parents[int(entry)] = int(handle.read().rpartition(")")[2].split()[1])  # after the command name
        except OSError:
            continue
    family, grown = {pid}, True
    while grown:
        below = {child for child, parent in parents.items() if parent in family} - family
        family |= below
        grown = bool(below)
    return family


LOOPBACK = ("0100007F", "0000000000000000FFFF00000100007F", "00000000000000000000000001000000")


class ListensAt(nn.Module):
    """A linear network that writes :func:`listening_sockets` to ``path`` on its first training-mode
    forward pass: what a run's Ray instance listens on while the run trains."""

    def __init__(self, obs_shape, num_outputs, path: str = ""):
        super().__init__()
        self.layer = nn.Linear(obs_shape[0], num_outputs)
        self.path, self.written = path, False

    def forward(self, obs):
        if torch.is_grad_enabled() and not self.written:
            import json
            import os

            with open(self.path, "w") as handle:
                json.dump({"run": os.getpid(), "family": sorted(descendants(os.getpid())),
                           "listening": listening_sockets()}, handle)
            self.written = True
        return self.layer(obs.float())


class MakesMarker(nn.Module):
    """A linear network that makes the directory ``marker`` as it is built: code a run directory's
    config would run if deeprl built it."""

    def __init__(self, obs_shape, num_outputs, marker: str = ""):
        super().__init__()
        import os

        os.makedirs(marker, exist_ok=True)
        self.layer = nn.Linear(obs_shape[0], num_outputs)

    def forward(self, obs):
        return self.layer(obs)
