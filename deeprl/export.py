"""``python -m deeprl.export RUN_DIR --format onnx|torchscript [--out PATH]``: a run's greedy policy,
observation -> action, as one file that loads without deeprl.

The policy is the one ``deeprl.evaluate`` replays: the newest checkpoint that verifies (a damaged
newer one is named and passed over; none that verifies is one line), with the run's own checks on
what its config may build. The file holds the network and the greedy head (the most probable
action, the squashed or clipped mean, the greedy Q action) and, where the run's env normalises its
observations (``env.normalize_observations``), the statistics it had at that checkpoint, folded in
as constants: the file takes the env's raw observations, ``[batch, *observation shape]``, and
returns actions as Gymnasium's spaces take them: a discrete action's index ``[batch]`` (the torch
CartPole's one-hot actions too), or the continuous action within its bounds ``[batch, *action shape]``.

* ``torchscript``: ``torch.jit.trace`` of the policy; ``torch.jit.load(path)(observation)``.
* ``onnx``: ``torch.onnx.export`` (its ``torch.export`` path) with a dynamic batch axis, input
  ``observation``, output ``action``; ``onnxruntime.InferenceSession(path).run(None, {"observation": x})``.
  Needs the ``export`` extra (``onnx``, ``onnxscript``; ``onnxruntime`` to run it).

A course-MDP method's policy is a table (``summary.json``'s ``policy``), not a network, and a recurrent
policy's action depends on a hidden state the file has no input for: such runs are refused in one line.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from deeprl.config import ConfigError
from deeprl.config.arguments import Once, OneLineParser, add_run_directory_flags
from deeprl.config.files import run_config

if TYPE_CHECKING:
    import torch

FORMATS = {"torchscript": ".pt", "onnx": ".onnx"}
EXPORT_DIR = "export"  # the default place in the run directory


def exported_policy(run_dir: str | Path, trust_run_code: bool = False, load_unverified: bool = False):
    """``(module, example observation)``: the run's greedy policy as a plain ``torch.nn.Module``
    (raw observation ``[batch, ...]`` -> action, on the CPU), and one observation batch from its env."""
    from torchrl.data import OneHot

    from deeprl.algos import catalogue
    from deeprl.algos.experts import carries_a_hidden_state
    from deeprl.config.validation import algorithm
    from deeprl.envs.normalisation import observation_normalizer
    from deeprl.evaluate import run_on_its_env
    from deeprl.nets.deploy import GreedyPolicy

    cfg = run_config(run_dir, trust_run_code=trust_run_code)
    if algorithm(cfg.algo.name, catalogue()).family == "tabular":
        raise ConfigError(f"run_dir: expected a run whose policy is a network; algo={cfg.algo.name}'s is a table "
                          f"(summary.json's policy)")
    if carries_a_hidden_state(cfg):
        raise ConfigError(f"run_dir: expected a feed-forward policy (observation -> action); this run's is recurrent "
                          f"(algo.recurrent={cfg.algo.recurrent}: its action depends on a hidden state carried between "
                          "steps, which the exported file has no input for)")
    _, env, policy = run_on_its_env(run_dir, 2, None, None, trust_run_code, load_unverified)
    normalizer = observation_normalizer(env)
    example = env.reset()["observation"]
    if normalizer is not None:  # the env's own observations, before its normaliser
        from tensordict import TensorDict

        example = normalizer.denorm(TensorDict(observation=example))["observation"]
    spec = env.observation_spec["observation"]
    module = GreedyPolicy(policy, len(spec.shape) - env.batch_dims, normalizer, index_actions=isinstance(env.action_spec, OneHot))
    return module.cpu().eval(), example.cpu()


def check_format_installed(fmt: str) -> None:
    """ONNX needs the export extra: said before anything is built (``importlib.util.find_spec`` imports nothing)."""
    import importlib.util

    if fmt == "onnx" and any(importlib.util.find_spec(name) is None for name in ("onnx", "onnxscript")):  # torch.onnx's exporter
        raise ConfigError('--format: onnx needs the export extra (pip install -e ".[export]")')


def links_on(path: Path) -> Path | None:
    """The first symbolic link on ``path`` as written, from the file up: each component of a relative
    path (the working directory is the user's), each of an absolute one below the filesystem's top
    level (``/tmp`` is a link on macOS)."""
    parts = path.parts
    start = 2 if path.is_absolute() else 1
    for end in range(len(parts), start - 1, -1):
        where = Path(*parts[:end])
        if where.is_symlink():
            return where
    return None


def check_output(path: Path, force: bool = False) -> None:
    """Refuse to write ``path`` where the file would land elsewhere or replace something: a link on
    the way (a planted ``RUN_DIR/export/policy.pt`` link would have the run's author choose what the
    export overwrites), a directory, an existing file unless ``force``, a place that cannot be written.
    One line for ``--out``."""
    linked = links_on(path)
    if linked is not None:
        raise ConfigError(f"--out: {linked} is a symbolic link (to {os.readlink(linked)}); the export writes a "
                          "file of its own, never through a link")
    if path.is_dir():
        raise ConfigError(f"--out: expected a file to write, got a directory ({path})")
    if path.exists() and not force:
        raise ConfigError(f"--out: {path} exists; give another --out, or --force to replace it")
    absolute = Path(os.path.abspath(path))
    parent = next(p for p in absolute.parents if p.exists())
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out: cannot write {path} ({parent} is not a directory this user can write in)")


def export(module, example: torch.Tensor, path: Path, fmt: str) -> None:
    """Write ``module`` to ``path`` in ``fmt``, traced on ``example`` with the batch axis left free.
    The file is written beside ``path`` and renamed into place: ``path`` is replaced, never written
    through (a link that appeared since :func:`check_output` is replaced, its target left alone)."""
    import logging
    import tempfile
    import warnings

    import torch

    logging.getLogger("torch.onnx").setLevel(logging.ERROR)  # notes on torchvision's operators, which no policy uses

    path.parent.mkdir(parents=True, exist_ok=True)
    handle, staged = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(handle)
    try:
        # the trace passes through TensorDict's Python-side shape checks, which it warns it cannot record:
        # they check the batch size the trace leaves free, not data
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if fmt == "torchscript":
                torch.jit.trace(module, example, check_trace=False).save(staged)
            else:
                check_format_installed(fmt)
                batch = torch.export.Dim("batch", min=1)
                torch.onnx.export(module, (example,), staged, input_names=["observation"], output_names=["action"],
                                  dynamic_shapes={"observation": {0: batch}}, dynamo=True, verbose=False)
        os.replace(staged, path)
    finally:
        if os.path.exists(staged):
            os.unlink(staged)


def how_to_load(path: Path, fmt: str, example: torch.Tensor, action: torch.Tensor) -> str:
    """The line that loads the file and acts, with the shapes and dtypes of what goes in and comes out."""
    shape = ", ".join(["batch", *map(str, example.shape[1:])])
    out = ", ".join(["batch", *map(str, action.shape[1:])])
    if action.is_floating_point():
        kind = "within the action bounds"
    elif action.ndim > 1:  # a MultiDiscrete policy's: one index per sub-action
        kind = "indices, one per sub-action, as gymnasium.spaces.MultiDiscrete takes them: env.step(action[0])"
    else:
        kind = "indices, as gymnasium.spaces.Discrete takes them: env.step(int(action[0]))"
    types = f"observation [{shape}] {str(example.dtype).replace('torch.', '')} -> action [{out}] " \
            f"{str(action.dtype).replace('torch.', '')}, {kind}"
    if fmt == "torchscript":
        return f'policy = torch.jit.load("{path}"); action = policy(observation)  # {types}'
    return (f'session = onnxruntime.InferenceSession("{path}"); action = session.run(None, {{"observation": observation}})[0]'
            f"  # numpy: {types}")


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="python -m deeprl.export",
                           description="Write a run's greedy policy (observation -> action) as one ONNX or TorchScript file.")
    parser.add_argument("run_dir", help="a run directory written by deeprl.train")
    parser.add_argument("--format", choices=sorted(FORMATS), required=True, action=Once, help="onnx or torchscript")
    parser.add_argument("--out", default=None, action=Once,
                        help="the file (default: RUN_DIR/export/policy.onnx or policy.pt); never an existing one "
                             "unless --force, never through a link")
    parser.add_argument("--force", action="store_true", help="replace the file --out names if it exists")
    add_run_directory_flags(parser)
    args = parser.parse_args(argv)
    path = Path(args.out) if args.out else Path(args.run_dir) / EXPORT_DIR / f"policy{FORMATS[args.format]}"
    try:
        check_output(path, args.force)  # before anything is built: a refusal writes nothing
        run_config(args.run_dir, trust_run_code=args.trust_run_code)  # the directory and its config, before torch loads
        check_format_installed(args.format)
        module, example = exported_policy(args.run_dir, args.trust_run_code, args.load_unverified)
        export(module, example, path, args.format)
    except OSError as err:  # the disk, or a directory that changed since the check: one line
        print(f"deeprl: error: --out: cannot write {path} ({err.strerror or err})", file=sys.stderr)
        sys.exit(2)
    except ConfigError as err:
        print(f"deeprl: error: {err}", file=sys.stderr)
        sys.exit(2)
    import torch  # loaded by now: the policy was built

    with torch.no_grad():
        action = module(example)
    print(f"exported: {path} (observation [batch, {', '.join(map(str, example.shape[1:]))}] -> action)")
    print(f"load it: {how_to_load(path, args.format, example, action)}")


if __name__ == "__main__":
    main()
