"""Does the default ``python -m deeprl.train algo=<algo>`` solve CartPole-v1, and how fast?

Runs the real CLI once per seed, one after another (so timings don't compete for the two
cores), and prints each run's 20-episode greedy evaluation and wall-clock, then a markdown
table for benchmarks/results/.

    python benchmarks/solve_cartpole.py                  # dqn, seeds 0 1 2
    python benchmarks/solve_cartpole.py --algo dqn --seeds 0 1 2 3 4 -- algo.lr=5e-4
"""

from __future__ import annotations

import argparse
import sys

from runner import train_once


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--algo", default="dqn")
    parser.add_argument("--env", default="cartpole")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default="runs/bench")
    parser.add_argument("overrides", nargs="*", help="extra key=value overrides for every run")
    args = parser.parse_args()
    rows = []
    for seed in args.seeds:
        summary, process_seconds = train_once(args.algo, args.env, seed, args.out, args.overrides)
        rows.append((seed, summary, process_seconds))
        print(f"seed {seed}: eval {summary['eval_return_mean']:.1f} ± {summary['eval_return_std']:.1f} "
              f"(solved={summary['solved']}), train {summary['wall_seconds']:.1f} s, "
              f"process {process_seconds:.1f} s, {summary['frames']} frames", flush=True)
    print("\n| algo | seed | eval return (20 ep.) | solved | training s | process s |")
    print("|---|---|---|---|---|---|")
    for seed, s, p in rows:
        print(f"| {args.algo} | {seed} | {s['eval_return_mean']:.1f} ± {s['eval_return_std']:.1f} | "
              f"{'yes' if s['solved'] else 'no'} | {s['wall_seconds']:.1f} | {p:.1f} |")
    if not all(s["solved"] for _, s, _ in rows):
        sys.exit(1)


if __name__ == "__main__":
    main()
