"""The decks' forms of DQN and REINFORCE (``configs/deck/``) beside deeprl's defaults on CartPole-v1:
time to a confirmed solve and the final evaluation on fresh episodes, per seed, measured the way
``deeprl.bench`` measures (each run its own process, one after another, 1 thread).

    python benchmarks/deck_forms.py --seeds 30 31 32 --out runs/deck-forms

writes ``deck-forms.md`` and ``deck-forms.json`` there, headed by the command, date, machine and
versions. REINFORCE's runs are capped at ``--reinforce-frames`` (without a baseline it may not
solve inside its default budget of a million frames).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from deeprl.bench import deeprl_solve, write_solve_report

FORMS = {"dqn": ["+deck=dqn"], "reinforce": ["+deck=reinforce"]}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=[30, 31, 32])
    parser.add_argument("--algos", nargs="+", default=sorted(FORMS), choices=sorted(FORMS))
    parser.add_argument("--reinforce-frames", type=int, default=300_000)
    parser.add_argument("--out", default="runs/deck-forms")
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for algo in args.algos:
        budget = [f"total_frames={args.reinforce_frames}"] if algo == "reinforce" else []
        for label, form in (("default", []), ("deck", FORMS[algo])):
            (out / label).mkdir(exist_ok=True)
            for seed in args.seeds:
                row = deeprl_solve(algo, "cartpole", seed, out / label, ["threads=1", "eval.video=false", *budget, *form])
                row["algo"] = f"{algo} ({label})"
                rows.append(row)
                print(json.dumps(row), flush=True)
    table = write_solve_report(out, "deck-forms", "python benchmarks/deck_forms.py " + " ".join(sys.argv[1:]), rows)
    print(table + f"\nwritten: {out / 'deck-forms.md'}")


if __name__ == "__main__":
    main()
