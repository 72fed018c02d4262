"""The trust rule (``deeprl/untrusted.py``; docs: "Run directories and checkpoints"), attacked: a run
directory, a checkpoint or demonstrations from someone else run no code on ``deeprl.evaluate``,
``resume=``, ``deeprl.export``, ``algo.expert=``, ``algo.sft=`` or ``algo.demonstrations=``, and
read nothing outside themselves. Each test plants one way in and checks, by a marker directory the
payload would make, that it did not run (and, where it can, that the same payload runs once the
user trusts the directory: the way in is real)."""

import json
import os
import pickle
import re
import shutil

import pytest
from conftest import REPO, copy_run, run_cli
from omegaconf import OmegaConf
from payloads import Payload, plant_pickled_leaf, read_manifest, redirect, write_manifest

import deeprl
from deeprl.config import ConfigError
from deeprl.run.checkpoints import DIGESTS, FileDigests
from deeprl.untrusted import DATA_DIGESTS, write_digests

NEWEST, OLDER = "checkpoint-000000000512", "checkpoint-000000000256"


@pytest.fixture
def run_dir(checkpointed_dqn, tmp_path):
    return copy_run(checkpointed_dqn, tmp_path)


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
    manifest = read_manifest(run_dir / "checkpoints" / NEWEST)  # listed too: only the pickle rule is left to refuse it
    manifest["components"]["q_network"]["files"] += ["state/planted/meta.json", "state/planted/other.pickle"]
    write_manifest(run_dir / "checkpoints" / NEWEST, manifest)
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


# ---- 1. a manifest's paths, and what it lists --------------------------------------------------------
BC_TINY = ["algo.expert_episodes=2", "algo.updates=2", "algo.batch_size=8", "eval.episodes=2", "logger=none",
           "eval.video=false"]
LOADERS = {  # each command that loads a run's newest checkpoint: the argument its lines name, its arguments
    "evaluate": ("run_dir", lambda run, tmp: ["deeprl.evaluate", str(run), "--episodes", "2"]),
    "resume": ("resume", lambda run, tmp: ["deeprl.train", f"resume={run}", "total_frames=768"]),
    "export": ("run_dir", lambda run, tmp: ["deeprl.export", str(run), "--format", "torchscript",
                                            "--out", str(tmp / "policy.pt")]),
    "expert": ("algo.expert", lambda run, tmp: ["deeprl.train", "algo=behaviour_cloning", f"algo.expert={run}",
                                                *BC_TINY, f"hydra.run.dir={tmp / 'bc'}"]),
}


@pytest.mark.parametrize("command", LOADERS)
def test_a_component_the_manifest_puts_outside_components_is_damage(run_dir, tmp_path, command):
    marker = tmp_path / "ran"
    where = redirect(run_dir / "checkpoints" / NEWEST, "q_network", marker)
    proc = run_cli(*LOADERS[command][1](run_dir, tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert (f"deeprl: skipped {NEWEST}: the manifest puts component 'q_network' at '{where}', outside "
            "components/") in proc.stdout
    assert not marker.exists()


def test_a_replay_buffer_the_manifest_puts_elsewhere_is_damage_on_resume(run_dir, tmp_path):
    marker = tmp_path / "ran"
    where = redirect(run_dir / "checkpoints" / NEWEST, "replay_buffer", marker)
    proc = run_cli(*LOADERS["resume"][1](run_dir, tmp_path))
    assert proc.returncode == 0, proc.stderr
    assert (f"deeprl: skipped {NEWEST}: the manifest puts component 'replay_buffer' at '{where}', outside "
            f"components/; renamed rejected-{NEWEST}") in proc.stdout
    assert f"resumed {run_dir} at 256 frames" in proc.stdout
    assert not marker.exists()


def test_a_component_taken_out_of_the_manifest_is_damage_not_a_traceback(run_dir, tmp_path):
    checkpoint = run_dir / "checkpoints" / NEWEST
    manifest = read_manifest(checkpoint)
    record = manifest["components"].pop("q_network")
    write_manifest(checkpoint, manifest)
    proc = run_cli(*LOADERS["evaluate"][1](run_dir, tmp_path))
    assert proc.returncode == 0, proc.stderr
    first = record["files"][0]
    assert proc.stdout.splitlines()[0] == (f"deeprl: skipped {NEWEST}: {record['path'].split('/')[-1]}/{first} has a "
                                           "digest but no component of the manifest lists it (a component was removed)")
    shutil.rmtree(checkpoint / record["path"])  # its files gone too, and the digests written anew: still damage
    redigest(checkpoint)
    for command in ("evaluate", "resume"):
        proc = run_cli(*LOADERS[command][1](run_dir, tmp_path))
        assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
        assert (f"deeprl: skipped {NEWEST}: the manifest has no component 'q_network', which this run loads (it was "
                "removed)") in proc.stdout


# ---- 2. interpolations that build nodes --------------------------------------------------------------
def test_an_interpolation_in_a_run_config_is_refused_unless_the_directory_is_trusted(run_dir, tmp_path):
    marker = tmp_path / "ran"
    text = (run_dir / "config.yaml").read_text()
    start = text.index("network:\n")
    end = text.index("\n", text.index("layer_norm:", start))
    hidden = 'network: "${oc.create:{_target_: nan_networks.MakesMarker, marker: \'' + str(marker) + '\'}}"'
    (run_dir / "config.yaml").write_text(text[:start] + hidden + text[end:])
    assert OmegaConf.load(run_dir / "config.yaml").network._target_ == "nan_networks.MakesMarker"  # what it builds
    for command in ("evaluate", "resume", "export"):
        key, args = LOADERS[command]
        proc = run_cli(*args(run_dir, tmp_path))
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr == (f"deeprl: error: network: {run_dir / 'config.yaml'} holds an interpolation, which deeprl "
                               "never writes (it saves configs resolved); a run directory's config is read as written "
                               "only if you trust it: --trust-run-code\n")
        assert not marker.exists()
    trusted = run_cli(*LOADERS["evaluate"][1](run_dir, tmp_path), "--trust-run-code")
    assert marker.is_dir(), trusted.stderr  # the flag is what lets it build: the way in is real


# ---- 3. demonstrations and datasets ------------------------------------------------------------------
@pytest.fixture
def demonstrations(run_dir, tmp_path):
    proc = run_cli("deeprl.evaluate", str(run_dir), "--episodes", "2", "--record")
    assert proc.returncode == 0, proc.stderr
    return run_dir / "demonstrations"


def test_recorded_demonstrations_carry_their_digests_and_load(demonstrations):
    from deeprl.algos.experts import load_demonstrations

    digests = json.loads((demonstrations / DATA_DIGESTS).read_text())
    assert "meta.json" in digests and "observation.memmap" in digests
    assert load_demonstrations(demonstrations).shape[0] > 0


@pytest.mark.parametrize("redigested", [False, True])
def test_a_pickled_leaf_in_demonstrations_is_refused_with_or_without_digests_to_match(demonstrations, tmp_path,
                                                                                       redigested):
    from deeprl.algos.experts import load_demonstrations

    marker = tmp_path / "ran"
    plant_pickled_leaf(demonstrations, marker)
    if redigested:  # whoever planted it wrote the digests anew: only the pickle rule stands in the way
        write_digests(demonstrations)
        why = "planted/other.pickle is a pickle that imports posix.mkdir (a directory of data loads tensors and JSON"
    else:
        why = "meta.json has"
    with pytest.raises(ConfigError, match=rf"^algo.demonstrations: {demonstrations} was refused: {re.escape(why)}"):
        load_demonstrations(demonstrations)
    with pytest.raises(ConfigError):
        load_demonstrations(demonstrations, load_unverified=True)
    assert not marker.exists()


def test_demonstrations_named_on_the_command_line_run_no_code_and_write_nothing(demonstrations, run_dir, tmp_path):
    marker = tmp_path / "ran"
    plant_pickled_leaf(demonstrations, marker)
    write_digests(demonstrations)
    out = tmp_path / "bc"
    proc = run_cli("deeprl.train", "algo=behaviour_cloning", f"algo.expert={run_dir}",
                   f"algo.demonstrations={demonstrations}", *BC_TINY, f"hydra.run.dir={out}")
    assert proc.returncode == 2
    assert proc.stderr.startswith(f"deeprl: error: algo.demonstrations: {demonstrations} was refused: planted/"
                                  "other.pickle is a pickle that imports posix.mkdir") and proc.stderr.count("\n") == 1
    assert not marker.exists() and not out.exists()


def test_demonstrations_without_digests_load_only_with_the_flag(demonstrations, run_dir, tmp_path):
    (demonstrations / DATA_DIGESTS).unlink()  # recorded before deeprl wrote digests
    args = ["deeprl.train", "algo=behaviour_cloning", f"algo.expert={run_dir}", f"algo.demonstrations={demonstrations}",
            *BC_TINY, f"hydra.run.dir={tmp_path / 'bc'}"]
    proc = run_cli(*args)
    assert proc.returncode == 2 and proc.stderr == (
        f"deeprl: error: algo.demonstrations: {demonstrations} was refused: no file digests (written before deeprl "
        "recorded them, or they were removed); load it without digests only if you trust it: --load-unverified\n")
    proc = run_cli(*args, "--load-unverified")
    assert proc.returncode == 0, proc.stderr


def test_demonstrations_that_do_not_fit_the_env_are_one_line_and_write_nothing(demonstrations, tmp_path):
    out = tmp_path / "gail"
    for value, why in [
        (demonstrations, f"expected observations of shape (3,) (this run's env), got (4,) in {demonstrations}"),
        ("/nonexistent", "expected a directory, got '/nonexistent' (no such path)"),
        (tmp_path, f"{tmp_path} was refused: no file digests"),
    ]:
        proc = run_cli("deeprl.train", "algo=gail", "env=pendulum", f"algo.demonstrations={value}", f"hydra.run.dir={out}")
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert proc.stderr.startswith(f"deeprl: error: algo.demonstrations: {why}"), proc.stderr
        assert not out.exists()


@pytest.mark.slow
def test_a_gail_run_s_copy_and_a_dagger_run_s_dataset_are_refused_on_resume(demonstrations, run_dir, tmp_path):
    marker = tmp_path / "ran"
    runs = {
        "gail": (["algo=gail", f"algo.demonstrations={demonstrations}", "total_frames=256", "env.num_envs=2",
                  "algo.frames_per_batch=64", "algo.minibatch_size=32", "algo.epochs=1", "eval.episodes=2",
                  "eval.video=false", "logger=none"], "demonstrations"),
        "dagger": (["algo=dagger", f"algo.expert={run_dir}", "algo.iterations=1", "algo.episodes=2", *BC_TINY],
                   "dataset"),
    }
    for name, (args, kept) in runs.items():
        run = tmp_path / name
        proc = run_cli("deeprl.train", *args, f"hydra.run.dir={run}")
        assert proc.returncode == 0, proc.stderr
        plant_pickled_leaf(run / kept, marker)
        write_digests(run / kept)
        log = (run / "train.log").read_text()
        proc = run_cli("deeprl.train", f"resume={run}")
        assert proc.returncode == 2, proc.stderr
        assert proc.stderr.startswith(f"deeprl: error: resume: {run / kept} was refused: planted/other.pickle is a "
                                      "pickle that imports posix.mkdir"), proc.stderr
        assert not marker.exists()
        if name == "gail":  # read before the run directory is taken: nothing written
            assert (run / "train.log").read_text() == log


# ---- 4. export's output ------------------------------------------------------------------------------
def test_export_never_writes_through_a_link_or_over_a_file(run_dir, tmp_path):
    precious = tmp_path / "precious"
    precious.write_text("keep me")
    link = tmp_path / "link.pt"
    link.symlink_to(precious)
    export = run_dir / "export"
    export.mkdir()
    (export / "policy.pt").symlink_to(precious)  # planted by the run's author
    base = ["deeprl.export", str(run_dir), "--format", "torchscript"]
    for args, line in [
        (["--out", str(link)], f"--out: {link} is a symbolic link (to {precious}); the export writes a file of its own, "
                               "never through a link"),
        ([], f"--out: {export / 'policy.pt'} is a symbolic link (to {precious}); the export writes a file of its own, "
             "never through a link"),
        (["--out", str(precious)], f"--out: {precious} exists; give another --out, or --force to replace it"),
        (["--out", str(tmp_path)], f"--out: expected a file to write, got a directory ({tmp_path})"),
        (["--out", "/proc/deeprl-policy.pt"], "--out: cannot write /proc/deeprl-policy.pt ("),
        (["--format", "onnx"], "format: expected once, got a second value ('onnx' after 'torchscript')"),
    ]:
        proc = run_cli(*base, *args)
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
        assert proc.stderr.startswith(f"deeprl: error: {line}") or proc.stderr.startswith(f"deeprl: error: --{line}"), \
            proc.stderr
        assert precious.read_text() == "keep me"
    proc = run_cli(*base, "--out", str(precious), "--force")  # the flag replaces the file, as a new one
    assert proc.returncode == 0, proc.stderr
    assert precious.read_bytes()[:2] == b"PK"  # TorchScript's zip


# ---- 6. the smaller ones -----------------------------------------------------------------------------
def test_a_refused_resume_writes_nothing(run_dir):
    for checkpoint in (run_dir / "checkpoints").glob("checkpoint-*"):
        manifest = read_manifest(checkpoint)
        shutil.rmtree(checkpoint / manifest["components"].pop(DIGESTS)["path"])
        write_manifest(checkpoint, manifest)
    before = {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=4096")
    assert proc.returncode == 2 and "verifies" in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
    after = {p.relative_to(run_dir): p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    assert after == before  # config.yaml, train.log as they were; no run.lock


def test_a_hard_linked_file_in_a_run_directory_is_refused_as_a_link(run_dir, tmp_path):
    other = tmp_path / "elsewhere.log"
    os.link(run_dir / "train.log", other)
    before = other.read_text()
    proc = run_cli("deeprl.train", f"resume={run_dir}", "total_frames=768")
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr == (f"deeprl: error: run directory: {run_dir / 'train.log'} is a hard link (2 names for one "
                           f"file); deeprl writes and deletes only inside {run_dir}, never through a link: remove it\n")
    assert other.read_text() == before


def test_a_billion_laughs_config_is_refused_at_once(run_dir, tmp_path):
    laughs = ['lol0: &l0 ["lol"]'] + [f"lol{i}: &l{i} [{', '.join([f'*l{i - 1}'] * 9)}]" for i in range(1, 10)]
    (run_dir / "config.yaml").write_text("\n".join(laughs) + "\nalgo: {name: dqn}\nenv: {name: cartpole}\n")
    for args in (["deeprl.evaluate", str(run_dir)], ["deeprl.compare", str(tmp_path)]):
        proc = run_cli(*args)  # within the run_cli timeout: expanded, it would be 9^9 strings
        assert proc.returncode == 2, proc.stderr
        assert "holds a YAML alias (*l0), which deeprl never writes and a reader would expand: refused" in proc.stderr


def test_a_behaviour_cloning_run_keeps_its_expert_s_path_absolute(run_dir, tmp_path):
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    shutil.move(str(run_dir), work / "expert")
    proc = run_cli("deeprl.train", "algo=behaviour_cloning", "algo.expert=expert", *BC_TINY, "hydra.run.dir=bc", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert OmegaConf.load(work / "bc" / "config.yaml").algo.expert == str(work / "expert")
    proc = run_cli("deeprl.evaluate", str(work / "bc"), "--episodes", "2", cwd=elsewhere)
    assert proc.returncode == 0, proc.stderr


def test_every_loader_reads_through_the_one_module():
    """The reads of bytes from outside are :mod:`deeprl.untrusted`'s: no module of deeprl's calls
    tensordict's ``load_memmap`` or an unpickler itself."""
    calls = {}
    for path in (REPO / "deeprl").rglob("*.py"):
        if path.name == "untrusted.py":
            continue
        text = path.read_text()
        for call in ("load_memmap(", "pickle.load", "torch.load(", "yaml.load(", "OmegaConf.load(run"):
            if call in text:
                calls.setdefault(str(path.relative_to(REPO)), []).append(call)
    assert not calls, calls

