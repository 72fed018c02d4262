"""The one door for bytes deeprl did not just write: a run directory's config and summary, its
checkpoints and replay buffer, demonstrations and datasets. Whatever passes here is data; nothing
in it runs code, and nothing is read from outside what it was given.

The rule is the one the most trusted loaders keep (safetensors, ``torch.load(weights_only=True)``,
Hugging Face's refusal to unpickle by default):

- **Tensors and JSON, no code.** A pickle is unpickled only if it builds nothing but dicts, lists,
  tuples, numbers and strings (:func:`pickle_imports`: every class or function it names is refused
  before anything is imported), and tensordict's loader is told not to unpickle at all
  (``allow_pickle=False``).
- **Every file is accounted for.** A directory deeprl wrote carries the size and SHA-256 of each of
  its files (:func:`write_digests`); a reader checks them all (:func:`digest_failure`), and a file
  the digests do not list is damage, like a changed one. One without digests, written before deeprl
  recorded them, loads only when the user says so (``--load-unverified``).
- **Nothing outside the directory.** A path a manifest names must resolve inside the directory
  (:func:`inside`), and a symbolic link, or a file with a second hard link, is refused
  (:func:`link_failure`): either would let the directory's author point a read, or a later write,
  anywhere the user can reach.
- **Plain YAML.** A run's ``config.yaml`` is written resolved, so an interpolation in one
  (``${oc.create:...}`` can build a ``_target_`` that no check of the file as written sees) was put
  there by someone else: it is refused unless the user trusts the directory. YAML aliases, which
  deeprl never writes and which nest into a billion laughs, are refused always, as is a file far
  larger than any config (:func:`read_yaml`).

Each refusal is a :class:`~deeprl.config.ConfigError` naming the argument or key (``run_dir``,
``resume``, ``algo.demonstrations``), the file, and what was found. This module imports no torch
until it loads tensors: the config layer reads run configs through it before torch loads.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import pickle
from pathlib import Path
from typing import Any

from deeprl.config.keys import ConfigError, error_line

DIGEST_FILE = "files.json"  # a checkpoint's digests component holds it
DATA_DIGESTS = "deeprl-digests.json"  # at the root of demonstrations and datasets deeprl wrote
PICKLES = (".pkl", ".pickle")  # tensordict's non-tensor leaves (other.pickle), TorchRL's prefetch.pkl
TRUST_FLAG = "--trust-run-code"
UNVERIFIED_FLAG = "--load-unverified"
MAX_YAML_BYTES = 1 << 20  # a run's config is a few kB; a megabyte is no config deeprl wrote
MAX_JSON_BYTES = 16 << 20  # summaries (a tabular policy's table included) and digest lists
NO_DIGESTS = "no file digests (written before deeprl recorded them, or they were removed)"


# ---- files ---------------------------------------------------------------------------------------
def link_failure(path: Path) -> str | None:
    """Why ``path`` is not a plain file or directory of its own: a symbolic link, or a file with more
    than one hard link (writing it, or reading it as this directory's, reaches the other name too)."""
    if path.is_symlink():
        return f"{path} is a symbolic link (to {os.readlink(path)})"
    if path.is_file() and path.stat().st_nlink > 1:
        return f"{path} is a hard link ({path.stat().st_nlink} names for one file)"
    return None


def links_under(root: Path, skip: tuple[str, ...] = ()) -> str | None:
    """The first :func:`link_failure` under ``root`` (``root`` itself may be a link: a directory on
    another disk), leaving out ``root``'s entries named in ``skip``."""
    for parent, dirs, files in os.walk(root):  # links to directories are listed in dirs, never entered
        if Path(parent) == Path(root):
            dirs[:] = [d for d in dirs if d not in skip]
            files = [f for f in files if f not in skip]
        for name in sorted(dirs + files):
            failure = link_failure(Path(parent, name))
            if failure:
                return failure
    return None


def inside(root: Path, relative: Any) -> Path | None:
    """``root / relative`` when that names a path inside ``root`` (no absolute path, no ``..``, no link
    on the way out), else None."""
    if not isinstance(relative, str) or not relative or "\\" in relative or Path(relative).is_absolute():
        return None
    if any(part in ("..", "") for part in relative.split("/")):
        return None
    path = root / relative
    try:
        path.resolve().relative_to(root.resolve())
    except ValueError:
        return None
    return path


class _NoImports(pickle.Unpickler):
    """An unpickler that builds only what pickle builds by itself (dicts, lists, tuples, numbers,
    strings, bytes): every class or function a pickle names goes through ``find_class``, refused here,
    so nothing is imported or called (the "restricting globals" recipe of Python's pickle docs)."""

    def find_class(self, module: str, name: str):
        raise pickle.UnpicklingError(f"{module}.{name}")


def pickle_imports(path: Path) -> str | None:
    """What ``path``'s pickle would import (``posix.mkdir``), or None when it needs nothing."""
    try:
        _NoImports(io.BytesIO(path.read_bytes())).load()
    except pickle.UnpicklingError as err:
        return str(err)
    except Exception as err:  # truncated or not a pickle: nothing of it is safe to hand to pickle.load
        return f"an unreadable pickle ({type(err).__name__})"
    return None


def pickle_failure(root: Path, files: list[Path], what: str = "directory") -> str | None:
    """Why one of ``files`` (under ``root``, a ``what``, checked for links already) would run code on
    load: a pickle that imports."""
    for file in files:
        name = file.relative_to(root).as_posix()
        if file.suffix in PICKLES and file.is_file():
            imports = pickle_imports(file)
            if imports is not None:
                return f"{name} is a pickle that imports {imports} (a {what} loads tensors and JSON, no code)"
    return None


# ---- digests -------------------------------------------------------------------------------------
def sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def file_digests(root: Path, skip: Path | None = None) -> dict[str, dict]:
    """The size and SHA-256 of every file under ``root`` (those under ``skip`` left out), by path
    relative to ``root``."""
    return {file.relative_to(root).as_posix(): {"size": file.stat().st_size, "sha256": sha256(file)}
            for file in sorted(root.rglob("*")) if file.is_file() and (skip is None or skip not in file.parents)}


def digest_failure(root: Path, digests: Any, skip: Path | None = None, what: str = "directory") -> str | None:
    """Why the files under ``root`` (a ``what``; those under ``skip`` left out) are not the ones
    ``digests`` recorded: one missing, of another size or SHA-256, or one the digests do not list."""
    if not isinstance(digests, dict) or not all(
            isinstance(want, dict) and isinstance(want.get("size"), int) and isinstance(want.get("sha256"), str)
            for want in digests.values()):
        return "unreadable file digests (expected a size and a SHA-256 per file)"
    for name, want in digests.items():
        file = inside(root, name)
        if file is None:
            return f"the digests name {name!r}, outside the directory"
        if not file.is_file() or file.is_symlink():
            return f"{name} is missing"
        size = file.stat().st_size
        if size != want["size"]:
            return f"{name} has {size} bytes, {want['size']} were written"
        if sha256(file) != want["sha256"]:
            return f"{name} does not match the SHA-256 recorded when it was written"
    for file in sorted(root.rglob("*")):
        name = file.relative_to(root).as_posix()
        if skip is not None and (file == skip or skip in file.parents):
            continue
        if (file.is_file() or file.is_symlink()) and name not in digests:
            return f"{name} is not in the file digests (added after the {what} was written)"
    return None


# ---- text: YAML and JSON -------------------------------------------------------------------------
def _text(path: Path, key: str, limit: int) -> str:
    linked = link_failure(path)
    if linked:
        raise ConfigError(f"{key}: {linked}; deeprl reads a run directory's own files, never through a link")
    size = path.stat().st_size
    if size > limit:
        raise ConfigError(f"{key}: {path} has {size} bytes; expected at most {limit} (no file deeprl writes there is larger)")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{key}: {path} is unreadable ({error_line(err)})") from None


def read_yaml(path: Path, key: str):
    """``path``'s YAML as an OmegaConf config, refusing what deeprl never writes and a reader cannot
    bound: a file over :data:`MAX_YAML_BYTES`, and aliases (``*name``), which expand on load."""
    import yaml
    from omegaconf import OmegaConf

    text = _text(path, key, MAX_YAML_BYTES)
    try:
        for event in yaml.parse(text):  # events: an alias is seen, not expanded
            if isinstance(event, yaml.AliasEvent):
                raise ConfigError(f"{key}: {path} holds a YAML alias (*{event.anchor}), which deeprl never writes "
                                  "and a reader would expand: refused")
        return OmegaConf.create(text)
    except ConfigError:
        raise
    except Exception as err:  # YAML's and OmegaConf's errors: a damaged or foreign file
        raise ConfigError(f"{key}: {path} is not a run's config ({error_line(err)})") from None


def interpolations(cfg) -> list[str]:
    """The dotted keys of ``cfg`` whose values are interpolations (``${...}``), in order."""
    from omegaconf import DictConfig, ListConfig, OmegaConf

    found: list[str] = []

    def walk(node, prefix: str) -> None:
        for k in (node.keys() if isinstance(node, DictConfig) else range(len(node))):
            if OmegaConf.is_interpolation(node, k):
                found.append(f"{prefix}{k}")
                continue
            if OmegaConf.is_missing(node, k):  # ``???``: a value left to be given, no interpolation
                continue
            child = node[k]  # not an interpolation: read as written
            if isinstance(child, (DictConfig, ListConfig)):
                walk(child, f"{prefix}{k}.")

    walk(cfg, "")
    return found


def check_no_interpolations(cfg, path: Path, key: str) -> None:
    """Refuse an interpolation in a run directory's config (deeprl saves it resolved, so one there is
    someone else's): ``${oc.create:...}`` and ``${oc.decode:...}`` build nodes, a ``_target_``
    included, that a check of the file as written does not see, and nested references expand."""
    found = interpolations(cfg)
    if found:
        raise ConfigError(f"{found[0]}: {path} holds an interpolation, which deeprl never writes (it saves configs "
                          f"resolved); a run directory's config is read as written only if you trust it: {TRUST_FLAG}")


def read_json(path: Path, key: str, limit: int = MAX_JSON_BYTES) -> Any:
    """``path``'s JSON, bounded in size, with NaN, Infinity and numbers beyond a float refused."""
    text = _text(path, key, limit)

    def finite(value: str) -> float:
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"{value} is not a finite number")
        return number

    def constant(name: str):
        raise ValueError(f"{name} is not a number JSON has")

    try:
        return json.loads(text, parse_float=finite, parse_constant=constant)
    except ValueError as err:
        raise ConfigError(f"{key}: {path} is not valid JSON ({error_line(err)})") from None


def read_scalars(path: Path, key: str) -> list[tuple[int, float, str]]:
    """The rows of a CSV logger's scalar file (``step,value``) as ``(step, value, the row as written)``;
    a row that is not two numbers is a ConfigError naming the file and the row."""
    rows = []
    for number, row in enumerate(_text(path, key, MAX_JSON_BYTES).splitlines(), 1):
        if not row:
            continue
        try:
            step, value = row.split(",")
            rows.append((int(float(step)), float(value), row))
        except ValueError:
            raise ConfigError(f"{key}: {path}: row {number}: expected step,value (two numbers), got {row[:60]!r}") from None
    return rows


# ---- summaries -----------------------------------------------------------------------------------
# Beyond this a score is no return an env gave: and the statistics compare takes (the squares of
# differences, summed over thousands of runs) stay finite.
MAX_MAGNITUDE = 1e150


def _number(value: Any, integer: bool = False) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return (isinstance(value, int) or not integer) and math.isfinite(value) and abs(value) <= MAX_MAGNITUDE


# summary.json's keys that a reader uses: (the check, what it expects); ``None`` is allowed where
# deeprl writes null (a run that crashed or diverged has no final evaluation).
SUMMARY_KEYS = {
    "seed": (lambda v: _number(v, integer=True), "an integer"),
    "frames": (lambda v: _number(v, integer=True) and v >= 0, "an integer >= 0"),
    "wall_seconds": (lambda v: _number(v) and v >= 0, "a number >= 0"),
    "crashed": (lambda v: isinstance(v, bool), "true or false"),
    "diverged": (lambda v: isinstance(v, bool), "true or false"),
    "solved": (lambda v: isinstance(v, bool), "true or false"),
    "eval_return_mean": (lambda v: v is None or _number(v), f"a finite number within ±{MAX_MAGNITUDE:g}, or null"),
    "solve_seconds": (lambda v: v is None or _number(v), "a number or null"),
    "solve_frames": (lambda v: v is None or _number(v), "a number or null"),
}
REQUIRED_SUMMARY_KEYS = ("eval_return_mean", "wall_seconds")  # what every reader of a summary uses


def read_summary(path: Path, key: str) -> dict:
    """A run's ``summary.json``, each key a reader uses of the type deeprl writes (:data:`SUMMARY_KEYS`);
    a finished run's (neither crashed nor diverged) ``eval_return_mean`` a number. Anything else is a
    ConfigError for ``key`` naming the file, the key, what was expected and what it holds."""
    summary = read_json(path, key)
    if not isinstance(summary, dict):
        raise ConfigError(f"{key}: {path} is not a run's summary (expected a JSON object, got {type(summary).__name__})")
    for name in REQUIRED_SUMMARY_KEYS:
        if name not in summary:
            raise ConfigError(f"{key}: {path}: {name}: expected {SUMMARY_KEYS[name][1]}, got nothing (the key is missing)")
    for name, (valid, expected) in SUMMARY_KEYS.items():
        if name in summary and not valid(summary[name]):
            raise ConfigError(f"{key}: {path}: {name}: expected {expected}, got {json.dumps(summary[name])[:60]}")
    if summary["eval_return_mean"] is None and not (summary.get("crashed") or summary.get("diverged")):
        raise ConfigError(f"{key}: {path}: eval_return_mean: expected a number for a run that neither crashed nor "
                          "diverged, got null")
    return summary


# ---- directories of tensors: demonstrations and datasets -----------------------------------------
def write_digests(root: Path) -> None:
    """Record the size and SHA-256 of every file deeprl just wrote under ``root`` (:data:`DATA_DIGESTS`)."""
    digests = file_digests(root)
    digests.pop(DATA_DIGESTS, None)
    (root / DATA_DIGESTS).write_text(json.dumps(digests, indent=1) + "\n")


def data_failure(root: Path, load_unverified: bool = False) -> str | None:
    """Why the directory of tensors ``root`` must not load: a link in it, a file its digests do not
    account for, a pickle that imports; one without digests only with ``load_unverified``."""
    linked = links_under(root)
    if linked:
        return f"{linked} (a directory of data holds its own files)"
    digests_file = root / DATA_DIGESTS
    if not digests_file.is_file():
        if not load_unverified:
            return NO_DIGESTS
        return pickle_failure(root, sorted(p for p in root.rglob("*") if p.is_file()), "directory of data")
    try:
        digests = read_json(digests_file, "digests")
    except ConfigError as err:
        return f"unreadable file digests ({err})"
    return digest_failure(root, digests, skip=digests_file, what="directory of data") or pickle_failure(
        root, [root / name for name in digests], "directory of data")


def load_tensors(path: str | Path, key: str, load_unverified: bool = False):
    """The TensorDict saved (``TensorDict.memmap``) in the directory ``path``, read back in memory,
    once :func:`data_failure` finds nothing wrong; tensordict is told to unpickle nothing."""
    root = Path(path)
    if not root.is_dir():
        raise ConfigError(f"{key}: expected a directory, got {str(path)!r} ({'a file' if root.exists() else 'no such path'})")
    failure = data_failure(root, load_unverified)
    if failure:
        hint = f"; load it without digests only if you trust it: {UNVERIFIED_FLAG}" if failure == NO_DIGESTS else ""
        raise ConfigError(f"{key}: {path} was refused: {failure}{hint}")
    from tensordict import TensorDict

    try:
        return TensorDict.load_memmap(root, allow_pickle=False).to_tensordict()
    except Exception as err:  # a foreign directory: which, and why, in one line
        raise ConfigError(f"{key}: {path} is not a directory of tensors TensorDict.memmap wrote ({error_line(err)})") from None


# ---- checkpoints ---------------------------------------------------------------------------------
def _manifest(path: Path) -> dict | str:
    """A checkpoint manifest's component records, each with a ``path`` in ``components/`` and a list
    of ``files``; or why not, in words."""
    try:
        records = read_json(path / "manifest.json", "manifest")["components"]
        for name, record in records.items():
            where = inside(path, record["path"])
            if where is None or where.parent != path / "components":
                return f"the manifest puts component {name!r} at {record['path']!r}, outside components/"
            if not isinstance(record["files"], list) or not all(isinstance(f, str) for f in record["files"]):
                return f"unreadable manifest (component {name!r} lists no files)"
    except ConfigError:
        return "unreadable manifest (not JSON)"
    except (KeyError, TypeError, AttributeError) as err:
        return f"unreadable manifest ({type(err).__name__})"
    return records


def checkpoint_failure(path: Path, digests_component: str, load_unverified: bool = False) -> str | None:
    """Why the TorchRL checkpoint directory ``path`` must not be loaded, or None. Its manifest's
    every component ``path`` must lie in ``components/``; the ``digests_component`` must list every
    file the components hold, and the components every file it lists, each with the size and SHA-256
    recorded when it was written; no link anywhere, no pickle that imports. A checkpoint without
    digests loads only with ``load_unverified`` (and then the rest of the rule still applies)."""
    if not (path / "manifest.json").is_file():
        return "no manifest.json"
    linked = links_under(path)
    if linked:
        return f"{linked.replace(str(path) + '/', '')} (a checkpoint holds its own files)"
    records = _manifest(path)
    if isinstance(records, str):
        return records
    components = path / "components"
    if digests_component not in records:
        if not load_unverified:
            return NO_DIGESTS
        return pickle_failure(components, sorted(p for p in components.rglob("*") if p.is_file()), "checkpoint")
    digests_dir = path / records[digests_component]["path"]
    try:
        digests = dict(read_json(digests_dir / DIGEST_FILE, "digests"))
    except (ConfigError, TypeError, ValueError):
        return "unreadable file digests"
    listed = {f"{Path(record['path']).name}/{file}" for name, record in records.items() if name != digests_component
              for file in record["files"]}
    unlisted = sorted(listed - set(digests)) + sorted(set(digests) - listed)
    if unlisted:
        why = "is in the manifest but has no digest" if unlisted[0] in listed else \
            "has a digest but no component of the manifest lists it (a component was removed)"
        return f"{unlisted[0]} {why}"
    return digest_failure(components, digests, skip=digests_dir, what="checkpoint") or pickle_failure(
        components, [components / name for name in digests], "checkpoint")


__all__ = ["DATA_DIGESTS", "DIGEST_FILE", "NO_DIGESTS", "checkpoint_failure", "check_no_interpolations", "pickle_failure",
           "data_failure", "digest_failure", "file_digests", "inside", "interpolations", "link_failure", "links_under",
           "load_tensors", "pickle_imports", "read_json", "read_scalars", "read_summary", "read_yaml", "sha256", "write_digests"]
