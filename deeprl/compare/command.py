"""``python -m deeprl.compare RUN_OR_SWEEP_DIR ...``: many runs -> one comparison, offline, from
the run directories deeprl writes (``config.yaml``, ``summary.json``, and ``tb/`` or ``csv/``).

The command line, and :func:`compare`, which runs the whole comparison (``deeprl/compare/__init__.py``
says what it writes)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from deeprl.compare.report import write_outputs
from deeprl.compare.runs import NORMALIZATIONS, find_runs, group_runs, latest_sweep, normalize_runs, read_curves
from deeprl.config import ConfigError
from deeprl.config.arguments import OneLineParser


def compare(dirs: list[Path], tag: str = "eval/episode_return", stat: str = "iqm", out: Path | None = None,
            normalize: str | None = None) -> dict:
    """Compare the runs below ``dirs``; writes everything to ``out`` and returns the summary.
    ``normalize="random,optimal"`` rescales returns by each env's references first."""
    if normalize is not None and normalize not in NORMALIZATIONS:
        raise ConfigError(f"--normalize: expected {' or '.join(NORMALIZATIONS)}, got {normalize!r}")
    missing = [str(d) for d in dirs if not Path(d).is_dir()]
    if missing:
        raise ConfigError(f"directories: expected run or sweep directories, got {', '.join(missing)} (not found)")
    skipped: list[str] = []
    runs = find_runs(dirs, skipped)
    curves = read_curves(runs, tag, skipped) if runs else False  # first: a run whose scalars are not numbers is skipped
    below = ", ".join(map(str, dirs))
    if not runs and skipped:  # one line: the first reason, and how many more
        more = f" (and {len(skipped) - 1} more runs)" if len(skipped) > 1 else ""
        raise ConfigError(f"directories: no run below {below} reads as deeprl wrote it: {skipped[0]}{more}")
    if not runs:
        raise ConfigError(f"directories: no deeprl runs (config.yaml and train.log) below {below}")
    for why in skipped:
        print(f"deeprl.compare: skipped {why}", file=sys.stderr)
    groups = group_runs(runs)
    envs = {r.config.get("env.name") for r in runs}
    if len(envs) > 1 and normalize is None:
        print(f"deeprl.compare: warning: the groups train on different envs ({', '.join(sorted(map(str, envs)))}) "
              "and their returns are not normalised: one table per env, pairs within an env", file=sys.stderr)
    normalized = normalize_runs(runs, tag) if normalize else None
    return write_outputs(Path(out) if out else Path(dirs[0]) / "compare", groups, runs, tag, stat, normalized, curves)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="python -m deeprl.compare", description=__doc__.split("\n\n")[0],
                           formatter_class=argparse.RawDescriptionHelpFormatter, label="deeprl.compare")
    parser.add_argument("dirs", nargs="*", type=Path, help="run or sweep directories (every run below them)")
    parser.add_argument("--latest", action="store_true", help="the newest sweep under multirun/")
    parser.add_argument("--tag", default="eval/episode_return", help="the TensorBoard scalar to draw")
    parser.add_argument("--stat", default="iqm", choices=["iqm", "mean"], help="the curves' statistic over seeds")
    parser.add_argument("--out", type=Path, default=None, help="where to write (default: <first dir>/compare)")
    parser.add_argument("--normalize", default=None, metavar="random,optimal",
                        help="rescale returns to (R - random) / (reference - random) per env (deeprl.references), "
                             "so that envs share one scale; adds the scores pooled over envs")
    args = parser.parse_args(argv)
    try:
        dirs = [*args.dirs, *([latest_sweep()] if args.latest else [])]
        if not dirs:
            raise ConfigError("directories: expected at least one run or sweep directory, or --latest")
        result = compare(dirs, args.tag, args.stat, args.out, args.normalize)
    except ConfigError as err:
        print(f"deeprl.compare: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    out = args.out or dirs[0] / "compare"
    written = [name for name in ("curves.png", "profile.png", "scores.md", "scores.csv", "scores.json", "tb/")
               if (out / name).exists()]
    print((out / "scores.md").read_text() + f"\nwritten: {out}/ ({', '.join(written)}): "
          f"{len(result['runs'])} runs in {len(result['groups'])} groups")
