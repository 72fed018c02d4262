"""How close does each method get to the value-iteration optimum on the course envs, and how fast?

Runs the real CLI (default configs, plus tuned/<algo>-<env>.yaml where it exists) for each
(algo, env, seed), one after another, and prints a markdown table: the greedy policy's share of
states with an optimal action, the return gap V*(start) - V^pi(start), the frames and the wall-clock.

    python benchmarks/course.py                        # the table of benchmarks/results/course-2026-12-13.md, seeds 0 1 2
    python benchmarks/course.py --pairs qlearning:gridworld sarsa:gridworld --seeds 0 1 2 3
"""

from __future__ import annotations

import argparse

from runner import train_once

DEFAULT_PAIRS = [
    "value_iteration:gridworld", "policy_iteration:gridworld",
    "qlearning:gridworld", "sarsa:gridworld", "expected_sarsa:gridworld", "linear_q:gridworld",
    "qlearning:frozenlake", "qlearning:cliffwalking", "sarsa:cliffwalking", "qlearning:taxi",
    "dqn:gridworld", "dqn:frozenlake",
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--pairs", nargs="+", default=DEFAULT_PAIRS, help="algo:env pairs")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", default="runs/bench-course")
    parser.add_argument("overrides", nargs="*", help="extra key=value overrides for every run")
    args = parser.parse_args()
    print("| algo | env | seed | optimal actions | return gap | eval return | frames | training s | process s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for pair in args.pairs:
        algo, env = pair.split(":")
        for seed in args.seeds:
            s, seconds = train_once(algo, env, seed, args.out, args.overrides)
            gap = "n/a" if s.get("return_gap") is None else f"{s['return_gap']:.4f}"
            print(f"| {algo} | {env} | {seed} | {100 * s['optimal_action_fraction']:.0f}% | {gap} | "
                  f"{s['eval_return_mean']:.2f} | {s['frames']} | {s['wall_seconds']:.1f} | {seconds:.1f} |", flush=True)


if __name__ == "__main__":
    main()
