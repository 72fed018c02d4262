"""A run that an exception ends (a bug, not bad input) says so in one line naming its train.log, exit
status 1; the log holds the traceback and summary.json records the crash."""

import pytest
from conftest import TINY, read_summary, run_cli

pytestmark = pytest.mark.slow


def test_a_crash_mid_run_is_one_line_naming_the_log_which_holds_the_traceback(tmp_path):
    run_dir = tmp_path / "run"
    proc = run_cli("deeprl.train", f"hydra.run.dir={run_dir}", *TINY, "network._target_=nan_networks.RaisesAfter",
                   "+network.calls=4")
    assert proc.returncode == 1, proc.stderr
    log = run_dir / "train.log"
    assert proc.stderr.strip() == (f"deeprl: error: the run crashed (RuntimeError: a bug in the network); the traceback "
                                   f"is in {log}")
    assert "Traceback" not in proc.stderr + proc.stdout
    text = log.read_text()
    crash = text[text.index("deeprl: the run crashed:\n"):]
    assert "Traceback (most recent call last):" in crash and "RuntimeError: a bug in the network\nits second line" in crash
    summary = read_summary(run_dir)
    assert summary["crashed"] is True and summary["diverged"] is False and summary["solved"] is False
    assert summary["error"] == "RuntimeError: a bug in the network"
    assert summary["crashed_at_frames"] == summary["frames"] >= 128  # past the warm-up, where updates begin
    assert summary["eval_return_mean"] is None
