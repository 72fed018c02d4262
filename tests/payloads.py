"""What an attacker plants in a run directory, a checkpoint or demonstrations (tests/test_untrusted.py):
each payload makes a marker directory if deeprl ever runs it."""

import json
import os
import pickle
import shutil


class Payload:
    """Unpickled, it makes ``marker`` (``os.mkdir``): what a malicious pickle would run."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return os.mkdir, (self.marker,)


def plant_pickled_leaf(directory, marker):
    """Give the tensordict saved in ``directory`` a non-tensor leaf, ``planted``, whose
    ``other.pickle`` makes ``marker`` when tensordict unpickles it (as its loader does by default)."""
    meta = json.loads((directory / "meta.json").read_text())
    meta["planted"] = {"type": "NonTensorData"}
    (directory / "meta.json").write_text(json.dumps(meta))
    (directory / "planted").mkdir()
    (directory / "planted" / "meta.json").write_text(json.dumps(
        {"_type": "<class 'tensordict.tensorclass.NonTensorData'>", "_metadata": None, "_is_non_tensor": True}))
    (directory / "planted" / "other.pickle").write_bytes(pickle.dumps({"data": Payload(marker)}))


def read_manifest(checkpoint):
    return json.loads((checkpoint / "manifest.json").read_text())


def write_manifest(checkpoint, manifest):
    (checkpoint / "manifest.json").write_text(json.dumps(manifest))


def redirect(checkpoint, component, marker):
    """Point ``component``'s manifest path at ``evil/<its directory>``, a copy holding a pickled leaf
    that makes ``marker``; the digests (of ``components/``) are left as written."""
    manifest = read_manifest(checkpoint)
    record = manifest["components"][component]
    evil = checkpoint / "evil" / record["path"].split("/")[-1]
    shutil.copytree(checkpoint / record["path"], evil)
    if component == "replay_buffer":
        (evil / "prefetch.pkl").write_bytes(pickle.dumps({"version": 1, "capacity": 0, "queue": Payload(marker)}))
    else:
        plant_pickled_leaf(evil / "state", marker)
    record["path"] = f"evil/{evil.name}"
    write_manifest(checkpoint, manifest)
    return record["path"]
