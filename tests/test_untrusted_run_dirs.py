"""A run directory from someone else runs no code on ``deeprl.evaluate`` or ``resume=``: its config
builds only the networks deeprl ships (``--trust-run-code`` for others), and its checkpoints load
tensors and JSON only, a pickle that would import anything being refused like damage. Each test
plants one way in and checks, by a marker directory the payload would make, that it did not run."""

import json
import os
import pickle
import shutil

import pytest
from conftest import copy_run, run_cli
from omegaconf import OmegaConf

import deeprl
from deeprl.checkpoints import DIGESTS, FileDigests
from deeprl.config import ConfigError

NEWEST, OLDER = "checkpoint-000000000512", "checkpoint-000000000256"


@pytest.fixture
def run_dir(checkpointed_dqn, tmp_path):
    return copy_run(checkpointed_dqn, tmp_path)


class Payload:
    """Unpickled, it makes ``marker`` (``os.mkdir``): what a malicious pickle would run."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.mkdir, (self.marker,)


def redigest(checkpoint):
    """Record every file of ``checkpoint`` anew, as whoever planted a file would: the digests then
    verify, and only deeprl's rule about what may load stands between the file and the loader."""
    components = checkpoint / "components"
    digests = next(components.glob(f"*-{DIGESTS}"))
    shutil.rmtree(digests)
    FileDigests().save(None, digests, args=(), kwargs={})


def _set_network(run_dir, network):
    cfg = OmegaConf.load(run_dir / "config.yaml")
    cfg.network = network
    OmegaConf.save(cfg, run_dir / "config.yaml")


@pytest.mark.slow
def test_a_network_target_deeprl_does_not_ship_is_not_imported_without_trust(run_dir, tmp_path):
    marker = tmp_path / "ran"
    # a module shipped in the directory, importable when the command runs from inside it
    (run_dir / "evil_net.py").write_text(f"import os\nos.mkdir({str(marker)!r})\n"
                                         "from deeprl.nets import MLP as Net\n")
    _set_network(run_dir, {"_target_": "evil_net.Net", "hidden_sizes": [64, 64]})
    refusal = (f"network._target_: {run_dir / 'config.yaml'} names code that deeprl does not ship ('evil_net.Net'); "
               "a run directory's config runs it only if you trust the directory: --trust-run-code")
    for args in (["deeprl.evaluate", str(run_dir), "--episodes", "2"], ["deeprl.train", f"resume={run_dir}"]):
        proc = run_cli(*args, cwd=run_dir)
        assert proc.returncode == 2 and proc.stderr == f"deeprl: error: {refusal}\n"
        assert not marker.exists()
    trusted = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--trust-run-code", cwd=run_dir)
    assert marker.is_dir(), trusted.stderr  # the flag is what lets it run: the vector is real


@pytest.mark.slow
def test_torch_hub_load_of_the_directory_s_hubconf_is_refused(run_dir, tmp_path):
    marker = tmp_path / "ran"
    (run_dir / "hubconf.py").write_text(f"import os\nos.mkdir({str(marker)!r})\n")
    _set_network(run_dir, {"_target_": "torch.hub.load", "repo_or_dir": str(run_dir), "model": "net", "source": "local"})
    proc = run_cli("deeprl.evaluate", str(run_dir))
    assert proc.returncode == 2 and "names code that deeprl does not ship ('torch.hub.load')" in proc.stderr
    assert not marker.exists()


def test_an_env_id_naming_a_module_is_refused_from_a_run_directory(run_dir):
    cfg = OmegaConf.load(run_dir / "config.yaml")
    cfg.env.id = "evil_env:Evil-v0"  # Gymnasium imports evil_env to make it
    OmegaConf.save(cfg, run_dir / "config.yaml")
    with pytest.raises(ConfigError, match=r"^env.id: .* names a module to import \('evil_env:Evil-v0'\)"):
        deeprl.evaluate_run(run_dir)


@pytest.mark.slow
def test_a_pickled_non_tensor_leaf_in_a_component_is_refused(run_dir, tmp_path):
    marker = tmp_path / "ran"
    state = next((run_dir / "checkpoints" / NEWEST / "components").glob("*-q_network")) / "state"
    meta = json.loads((state / "meta.json").read_text())
    meta["planted"] = {"type": "NonTensorData"}  # tensordict unpickles such a leaf's other.pickle
    (state / "meta.json").write_text(json.dumps(meta))
    (state / "planted").mkdir()
    (state / "planted" / "meta.json").write_text(json.dumps(
        {"_type": "<class 'tensordict.tensorclass.NonTensorData'>", "_metadata": None, "_is_non_tensor": True}))
    (state / "planted" / "other.pickle").write_bytes(pickle.dumps({"data": Payload(marker)}))
    redigest(run_dir / "checkpoints" / NEWEST)
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines()[0] == (
        f"deeprl: skipped {NEWEST}: {state.parent.name}/state/planted/other.pickle is a pickle that imports "
        "posix.mkdir (a checkpoint loads tensors and JSON, no code)")
    assert not marker.exists()


@pytest.mark.slow
def test_a_replay_buffer_prefetch_pickle_that_imports_is_refused_on_resume(run_dir, tmp_path):
    marker = tmp_path / "ran"
    buffer = next((run_dir / "checkpoints" / NEWEST / "components").glob("*-replay_buffer"))
    assert pickle.loads((buffer / "prefetch.pkl").read_bytes())["queue"] == ()  # TorchRL's own: plain values, loads
    (buffer / "prefetch.pkl").write_bytes(pickle.dumps({"version": 1, "capacity": 0, "queue": Payload(marker)}))
    redigest(run_dir / "checkpoints" / NEWEST)
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert proc.returncode == 0, proc.stderr
    assert (f"deeprl: skipped {NEWEST}: {buffer.name}/prefetch.pkl is a pickle that imports posix.mkdir (a checkpoint "
            f"loads tensors and JSON, no code); renamed rejected-{NEWEST}") in proc.stdout
    assert f"resumed {run_dir} at 256 frames" in proc.stdout
    assert not marker.exists()


def test_hydra_s_experimental_rerun_which_unpickles_its_file_is_refused(tmp_path):
    marker = tmp_path / "ran"
    planted = tmp_path / "config.pickle"
    planted.write_bytes(pickle.dumps(Payload(marker)))
    proc = run_cli("deeprl.train", "--experimental-rerun", str(planted), cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr == ("deeprl: error: --experimental-rerun: refused: Hydra unpickles the file it is given, which "
                           "can run any code; continue a run with resume=<run dir>, or repeat the command its train.log "
                           "records\n")
    assert not marker.exists()
