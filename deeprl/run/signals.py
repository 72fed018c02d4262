"""SIGINT and SIGTERM outside the training loop's batches: one line and the shell's exit status.

Inside a deep agent's loop, TorchRL's ``StopOnSignal`` turns the first signal into a request that
the loop answers at its batch's end, with a checkpoint (``deeprl.run.session.Session.end_batch``). Before
the loop (imports, building the envs, restoring a checkpoint: half of a short run's wall-clock),
in a tabular run, and on a second signal, there is no batch to finish: the signal raises
:class:`Signalled` at once, and ``deeprl.train`` says which in one line. Python's defaults would be
a silent death for SIGTERM and a ``KeyboardInterrupt`` traceback for SIGINT. This module imports
nothing heavy, so ``deeprl.train`` installs the handlers before torch is imported.
"""

from __future__ import annotations

import contextlib
import signal
import threading  # here, not in the handler: an import from a handler that interrupted one can deadlock

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Signalled(BaseException):
    """SIGINT or SIGTERM where no batch could finish first. A BaseException, as KeyboardInterrupt
    is: ``except Exception`` (a crash being recorded) lets it through."""

    def __init__(self, signal_name: str, twice: bool = False):
        super().__init__(f"{signal_name}{' twice' if twice else ''}")
        self.signal_name, self.twice = signal_name, twice

    @property
    def status(self) -> int:
        return 128 + getattr(signal, self.signal_name)  # the shell's convention: 130 SIGINT, 143 SIGTERM


def signalled_in(err: BaseException) -> Signalled | None:
    """The :class:`Signalled` that ``err`` was raised while handling, if any: a signal raised inside
    a library's context manager can end in another error there (TorchRL's parameter swap, say)."""
    seen = set()
    while err is not None and id(err) not in seen:
        if isinstance(err, Signalled):
            return err
        seen.add(id(err))
        err = err.__cause__ or err.__context__
    return None


def _importing(frame) -> bool:
    """Whether ``frame`` runs inside an import (a module's body, an extension's initialisation)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


# How long a signal that found an import under way waits before it is delivered again: imports end
# within seconds (torch and TorchRL are the longest), and the signal is checked again every 50 ms.
REDELIVERY_S = 0.05


def raise_signalled(number: int, frame, twice: bool = False) -> None:
    """Raise :class:`Signalled` where the signal interrupted, or, inside an import, deliver it again a
    moment later. An exception raised in the middle of a module's body leaves the half-run module in
    ``sys.modules``: the next import of it finds names missing (numpy without ``multiply``), a C
    extension can abort, and a library's fallback import can swallow the exception. The handler runs
    inside the import and cannot wait for its end, so it returns and has the signal sent again."""
    if _importing(frame):
        again = threading.Timer(REDELIVERY_S, signal.pthread_kill, (threading.main_thread().ident, number))
        again.daemon = True  # a command that ends meanwhile ends as it would have: no thread holds its exit back
        again.start()
        return
    raise Signalled(signal.Signals(number).name, twice=twice)


@contextlib.contextmanager
def raising_on_signals():
    """While inside, SIGINT and SIGTERM raise :class:`Signalled`; the previous handlers after."""
    previous = {number: signal.signal(number, raise_signalled) for number in SIGNALS}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _exit_while_starting(number: int, frame) -> None:
    import os
    import sys

    name = signal.Signals(number).name
    print(f"deeprl: interrupted ({name}) while starting; nothing was written", file=sys.stderr, flush=True)
    # at once: an exception raised here can surface wrapped in another (Python wraps what a class's
    # __set_name__ raises in a RuntimeError) and print a traceback; nothing is written yet to clean up
    os._exit(128 + number)


def exit_quietly_while_starting() -> None:
    """From the first instant of a ``python -m deeprl.<command>`` (the package's own import, before
    the command's module and its imports run): SIGINT and SIGTERM exit at once with one line and the
    shell's status. Nothing has been written yet; each command installs its own handlers once it starts."""
    for number in SIGNALS:  # as the command's own handlers do, whatever the launcher left (a background job's SIG_IGN)
        signal.signal(number, _exit_while_starting)


__all__ = ["SIGNALS", "Signalled", "exit_quietly_while_starting", "raise_signalled", "raising_on_signals", "signalled_in"]
