"""A damaged checkpoint never loads: each file's size and SHA-256 are recorded as it is written
and verified before it is read; resume and evaluate fall back to the newest checkpoint that
verifies, naming what they skipped and why, and refuse in one line when none does."""

import shutil

import pytest
from conftest import copy_run, read_summary, run_cli

import deeprl

pytestmark = pytest.mark.slow

NEWEST, OLDER = "checkpoint-000000000512", "checkpoint-000000000256"


@pytest.fixture
def trained(checkpointed_dqn):
    return checkpointed_dqn


_copy = copy_run


DAMAGE = {
    "truncated tensor": (lambda c: next(c.glob("*q_network/state/*.memmap")).write_bytes(b""), "has 0 bytes"),
    "empty run_state": (lambda c: next(c.glob("*run_state/value.json")).write_text(""), "value.json has 0 bytes"),
    "empty meta.json": (lambda c: next(c.glob("*q_network/state/meta.json")).write_text(""), "meta.json has 0 bytes"),
    "deleted tensor": (lambda c: next(c.glob("*q_network/state/*.memmap")).unlink(), ".memmap is missing"),
    "flipped byte": (lambda c: _flip(next(c.glob("*q_network/state/*.memmap"))), "does not match the SHA-256"),
}


def _flip(path):
    data = bytearray(path.read_bytes())
    data[0] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_newest_checkpoint_is_skipped_with_its_reason(trained, tmp_path, damage):
    run_dir = _copy(trained, tmp_path)
    intact = deeprl.evaluate_run(run_dir, episodes=3)  # newest, intact
    older_dir = _copy(trained, tmp_path / "older")
    shutil.rmtree(older_dir / "checkpoints" / NEWEST)
    older = deeprl.evaluate_run(older_dir, episodes=3)
    harm, reason = DAMAGE[damage]
    harm(run_dir / "checkpoints" / NEWEST / "components")

    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "3")
    assert proc.returncode == 0, proc.stderr
    skipped = proc.stdout.splitlines()[0]
    assert skipped.startswith(f"deeprl: skipped {NEWEST}: ") and reason in skipped, skipped
    assert f"mean return {older.double().mean():.2f}" in proc.stdout  # the older checkpoint's policy
    assert intact.shape == older.shape

    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0, resumed.stderr
    assert f"deeprl: skipped {NEWEST}: " in resumed.stdout and f"renamed rejected-{NEWEST}" in resumed.stdout
    assert f"resumed {run_dir} at 256 frames" in resumed.stdout  # from the older one
    assert read_summary(run_dir)["frames"] == 768
    assert (run_dir / "checkpoints" / f"rejected-{NEWEST}").is_dir()  # kept for a look, out of the rotation


def test_no_verified_checkpoint_is_one_line_and_exit_2(trained, tmp_path):
    run_dir = _copy(trained, tmp_path)
    shutil.rmtree(run_dir / "checkpoints" / OLDER)
    (run_dir / "checkpoints" / NEWEST / "manifest.json").unlink()
    (run_dir / "checkpoints" / "checkpoint-000000000768").mkdir()  # an empty one a killed save might leave
    (run_dir / "checkpoints" / "checkpoint-000000000768" / "manifest.json").write_text("")
    for args in (["deeprl.evaluate", str(run_dir)], ["deeprl.train", f"resume={run_dir}", "total_frames=1024"]):
        proc = run_cli(*args)
        assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
        key = "run_dir" if args[0] == "deeprl.evaluate" else "resume"
        assert proc.stderr.strip().splitlines()[-1] == (
            f"deeprl: error: {key}: no checkpoint under {run_dir / 'checkpoints'} verifies "
            f"(checkpoint-000000000768: unreadable manifest (not JSON); {NEWEST}: no manifest.json)")


def test_staging_directories_left_by_killed_saves_are_removed_at_the_next_start(trained, tmp_path):
    run_dir = _copy(trained, tmp_path)
    stale = run_dir / "checkpoints" / ".checkpoint-000000000768.stage-0123abcd"
    (stale / "components").mkdir(parents=True)
    (stale / "components" / "half-written.memmap").write_bytes(b"\0" * 1000)
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert proc.returncode == 0, proc.stderr
    assert "deeprl: removed .checkpoint-000000000768.stage-0123abcd, left by a save that was killed" in proc.stdout
    assert not stale.exists() and (run_dir / "checkpoints" / "checkpoint-000000000768").is_dir()


def test_a_pruning_left_by_a_kill_is_removed_at_the_next_start(trained, tmp_path):
    run_dir = _copy(trained, tmp_path)
    tombstone = run_dir / "checkpoints" / ".checkpoint-000000000128.delete-0123abcd"  # a whole checkpoint, renamed
    shutil.copytree(run_dir / "checkpoints" / OLDER, tombstone)
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert proc.returncode == 0, proc.stderr
    assert "deeprl: removed .checkpoint-000000000128.delete-0123abcd, left by a pruning that was killed" in proc.stdout
    assert not tombstone.exists()


def test_a_file_the_digests_do_not_list_is_refused(trained, tmp_path):
    import torch

    run_dir = _copy(trained, tmp_path)
    older_dir = _copy(trained, tmp_path / "older")
    shutil.rmtree(older_dir / "checkpoints" / NEWEST)
    older = deeprl.evaluate_run(older_dir, episodes=3)
    q_network = next((run_dir / "checkpoints" / NEWEST / "components").glob("*-q_network"))
    # TorchRL loads a state.pt in place of the tensors beside it (the weights an evaluation went from 305 to 8.5 with)
    torch.save({"planted": torch.zeros(1)}, q_network / "state.pt")
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "3")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0] == (f"deeprl: skipped {NEWEST}: {q_network.name}/state.pt is not in the file "
                                           "digests (added after the checkpoint was written)")
    assert proc.stdout.splitlines()[1].endswith(f"mean return {older.double().mean():.2f} ± "
                                                f"{older.double().std(unbiased=False):.2f} over 3 greedy episodes "
                                                f"(min {older.min():.2f}, max {older.max():.2f})")


def _drop_digests(checkpoint):
    import json

    manifest = json.loads((checkpoint / "manifest.json").read_text())
    record = manifest["components"].pop("zz_file_digests")
    shutil.rmtree(checkpoint / record["path"])
    (checkpoint / "manifest.json").write_text(json.dumps(manifest))


def test_a_checkpoint_without_digests_is_damage_unless_the_user_loads_it_unverified(trained, tmp_path):
    run_dir = _copy(trained, tmp_path)
    _drop_digests(run_dir / "checkpoints" / NEWEST)
    _flip(next((run_dir / "checkpoints" / NEWEST / "components").glob("*q_network/state/*.memmap")))  # unseen damage
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0] == (f"deeprl: skipped {NEWEST}: no file digests (written before deeprl recorded "
                                           "them, or they were removed)")
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert resumed.returncode == 0 and f"resumed {run_dir} at 256 frames" in resumed.stdout, resumed.stderr


def test_a_checkpoint_from_before_the_digests_loads_with_the_flag_and_a_note(trained, tmp_path):
    run_dir = _copy(trained, tmp_path)
    for checkpoint in (run_dir / "checkpoints").glob("checkpoint-*"):
        _drop_digests(checkpoint)
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert proc.returncode == 2
    assert proc.stderr == (f"deeprl: error: run_dir: no checkpoint under {run_dir / 'checkpoints'} verifies ({NEWEST}: "
                           "no file digests (written before deeprl recorded them, or they were removed); "
                           f"{OLDER}: no file digests (written before deeprl recorded them, or they were removed)); "
                           "load one without digests only if you trust it: "
                           "--load-unverified\n")
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--load-unverified")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"deeprl: note: {NEWEST} has no file digests (written before deeprl recorded them, "
                                  "or they were removed); loading it unverified "
                                  "(--load-unverified)\n")
    resumed = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768", "--load-unverified")
    assert resumed.returncode == 0 and f"resumed {run_dir} at 512 frames" in resumed.stdout, resumed.stderr
