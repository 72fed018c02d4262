"""Do the defaults' solves hold up? Each default (``configs/tuned/<algo>-<env>.yaml``) trained on each
seed, then its final evaluation on fresh episodes: the figure a user sees at the end of a run.

    python benchmarks/finals.py --task pendulum --algos ppo sac td3 --seeds 0 1 2 --out runs/finals

writes ``finals.md`` and ``finals.json`` there, headed by the command, date, machine and versions:
per run, the frames of the confirmed solve, how many first solves a second evaluation refused,
the final evaluation's mean return and whether it reaches the env's solved return. Each run is its
own process, one after another, with 1 thread (``deeprl.bench``'s way); ``--overrides`` are
added to every run (to measure a lever before it becomes a default). ``--long-eval N`` then
replays each run's final policy for N more greedy episodes (``deeprl.evaluate_run``, env seed
``--long-eval-seed``): 20 episodes draw a policy's mean return with a standard error of about 25
on Pendulum (episodes spread ~110 around it), N = 200 tells levers apart that 20 cannot.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from deeprl.bench import deeprl_solve, provenance

SOLVED = {"cartpole": 475.0, "pendulum": -200.0}  # the envs' solved_return defaults (deeprl/config/envs.py)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(SOLVED), default="pendulum")
    parser.add_argument("--algos", nargs="+", required=True)
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--overrides", nargs="*", default=[])
    parser.add_argument("--out", default="runs/finals")
    parser.add_argument("--long-eval", type=int, default=0, help="greedy episodes of each final policy after the run")
    parser.add_argument("--long-eval-seed", type=int, default=12345)
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for algo in args.algos:
        for seed in args.seeds:
            row = deeprl_solve(algo, args.task, seed, out, ["threads=1", "eval.video=false", *args.overrides])
            row["passes"] = row["final_eval"] >= SOLVED[args.task]
            if args.long_eval:
                import deeprl

                returns = deeprl.evaluate_run(out / f"deeprl-{algo}-s{seed}", episodes=args.long_eval, seed=args.long_eval_seed)
                row["long_eval"] = float(returns.mean())
            rows.append(row)
            print(json.dumps(row), flush=True)
    command = "python benchmarks/finals.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    long = f" {args.long_eval} more episodes |" if args.long_eval else ""
    lines = ["| algo | seed | confirmed solve at frames | unconfirmed first solves | final eval | passes |" + long
             + " process s |", "|---|---|---|---|---|---|" + ("---|" if long else "") + "---|"]
    lines += [f"| {r['algo']} | {r['seed']} | {r['frames_to_solve'] or '—'} | {r['unconfirmed_solves']} "
              f"| {r['final_eval']:.1f} | {'yes' if r['passes'] else 'no'} |"
              + (f" {r['long_eval']:.1f} |" if long else "") + f" {r['process_seconds']:.0f} |" for r in rows]
    table = "\n".join(lines) + "\n"
    passed = sum(r["passes"] for r in rows)
    (out / "finals.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n"
                                   f"{table}\n{passed} of {len(rows)} final evaluations pass.\n")
    (out / "finals.json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(table + f"\n{passed} of {len(rows)} pass; written: {out / 'finals.md'}")


if __name__ == "__main__":
    main()
