"""Time-to-solve of two checkouts of deeprl, measured in the same sitting: seed by seed, the first
checkout's run then the second's, each its own process (``deeprl.bench``'s ``deeprl_solve``:
a confirmed solve, then the final evaluation on fresh episodes), so that the machine's drift
falls on both alike.

    git worktree add /tmp/before <commit>
    python benchmarks/checkouts.py /tmp/before . --task cartpole --algos dqn ppo --seeds 30 31 32 --out runs/checkouts

Each checkout's runs import its own ``deeprl`` (``PYTHONPATH``, from a neutral working directory).
Writes ``checkouts.md`` and ``checkouts.json``, headed by the command, date, machine and versions.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from deeprl.bench import deeprl_solve, write_solve_report


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("first", help="a checkout of deeprl (the baseline)")
    parser.add_argument("second", help="another checkout")
    parser.add_argument("--task", default="cartpole")
    parser.add_argument("--algos", nargs="+", default=["dqn", "ppo"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[30, 31, 32])
    parser.add_argument("--out", default="runs/checkouts")
    args = parser.parse_args(argv)
    out = (Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")).resolve()
    checkouts = {"first": Path(args.first).resolve(), "second": Path(args.second).resolve()}
    for label in checkouts:
        (out / label).mkdir(parents=True, exist_ok=True)
    os.chdir(out)  # not a checkout: each run imports deeprl from its PYTHONPATH alone
    rows = []
    for algo in args.algos:
        for seed in args.seeds:
            for label, path in checkouts.items():
                os.environ["PYTHONPATH"] = str(path)
                row = deeprl_solve(algo, args.task, seed, out / label, ["threads=1", "eval.video=false"])
                row["algo"], row["framework"] = algo, f"{label}: {path.name}"
                rows.append(row)
                print(json.dumps(row), flush=True)
    command = "python benchmarks/checkouts.py " + " ".join(sys.argv[1:])
    table = write_solve_report(out, "checkouts", command, rows, checkouts={k: str(v) for k, v in checkouts.items()})
    print(table + f"\nwritten: {out / 'checkouts.md'}")


if __name__ == "__main__":
    main()
