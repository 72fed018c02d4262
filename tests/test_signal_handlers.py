"""The handlers that turn SIGINT and SIGTERM into :class:`deeprl.run.signals.Signalled` before the
training loop, in-process: where the exception may be raised, and where it must wait."""

import os
import signal
import sys
import time

import pytest

from deeprl.run.signals import Signalled, raising_on_signals
from deeprl.train import command


def _wait_for_signal(seconds: float = 5.0) -> None:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        time.sleep(0.01)
    raise AssertionError("no signal was raised")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_during_an_import_lets_the_module_finish_and_is_raised_after_it(tmp_path, monkeypatch, sig):
    """Raised in the middle of a module's body, the exception would leave a half-run module in
    ``sys.modules``, whose next import finds names missing."""
    (tmp_path / "signalled_while_imported.py").write_text(
        f"import os, signal, time\nos.kill(os.getpid(), signal.{sig.name})\ntime.sleep(0.3)\nLAST_LINE = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "signalled_while_imported", raising=False)
    with raising_on_signals(), pytest.raises(Signalled) as raised:
        import signalled_while_imported  # noqa: F401

        _wait_for_signal()
    assert raised.value.signal_name == sig.name and raised.value.status == 128 + sig
    assert sys.modules["signalled_while_imported"].LAST_LINE  # the module ran to its end


def test_a_signal_outside_an_import_is_raised_where_it_arrives_and_the_handlers_are_put_back():
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Signalled) as raised, raising_on_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1.0)  # interrupted at once: well within this
        raise AssertionError("no signal was raised")
    assert str(raised.value) == "SIGTERM"
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_signal_that_a_library_turned_into_its_own_error_is_still_one_line(monkeypatch, capsys):
    """OmegaConf raises its own error while a Signalled is handled (its ``__cause__`` cleared, its
    context kept): the command still says the signal, with its status."""
    def composing(argv):
        try:
            raise Signalled("SIGTERM")
        except Signalled:
            raise ValueError("full_key: defaults") from None

    monkeypatch.setattr(command, "_main", composing)
    with pytest.raises(SystemExit) as exited:
        command.main([])
    assert exited.value.code == 143
    assert capsys.readouterr().err == "deeprl: interrupted (SIGTERM) before the run began; nothing was written\n"


def test_a_signal_while_a_run_takes_its_directory_leaves_no_lock_behind(tmp_path, monkeypatch):
    """Before its config is written the run has not begun: the CLI says "nothing was written" and
    removes the directory it made, so the lock file must go too."""
    from deeprl.run import directory as run_module
    from deeprl.train import resolve_config

    def signalled(*args, **kwargs):
        raise Signalled("SIGTERM")

    monkeypatch.setattr(run_module, "atomic_write_text", signalled)
    with pytest.raises(Signalled):
        run_module.Run(resolve_config([]), tmp_path / "run")
    assert list((tmp_path / "run").iterdir()) == []


def test_a_signal_between_a_files_write_and_its_rename_leaves_no_temporary_file(tmp_path, monkeypatch):
    """The run's config is written to a temporary file and renamed: a signal in between must not
    leave the temporary file in a directory the CLI then says nothing was written to."""
    from deeprl.run import directory as run_module
    from deeprl.train import resolve_config

    def signalled(*args, **kwargs):
        raise Signalled("SIGINT")

    monkeypatch.setattr(run_module.os, "replace", signalled)
    with pytest.raises(Signalled):
        run_module.Run(resolve_config([]), tmp_path / "run")
    assert list((tmp_path / "run").iterdir()) == []
