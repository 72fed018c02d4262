"""Q-learning on the decks' converged gridworld (living reward 0, noise 0.2, gamma 0.9: CSE 478 Robot
Autonomy's value-iteration slide) under three configs, each the real CLI per seed: the default
(configs/tuned/qlearning-gridworld.yaml), the decks' own settings (alpha 0.1 constant, epsilon 1 -> 0.05)
and configs/deck/qlearning-gridworld.yaml. For each run: the share of states where the greedy policy is
optimal, and the largest gap between a learnt utility max_a Q(s, a) and the deck's printed V*.

    python benchmarks/deck_gridworld.py
    python benchmarks/deck_gridworld.py --seeds 3 4 5 6 7
"""

from __future__ import annotations

import argparse
import ast
import json
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

from deeprl.bench import provenance

DECK = {(1, 3): 0.64, (2, 3): 0.74, (3, 3): 0.85, (1, 2): 0.57, (3, 2): 0.57, (1, 1): 0.49, (2, 1): 0.43, (3, 1): 0.48,
        (4, 1): 0.28}  # the deck's V*, off the terminals
CONFIGS = {
    "default": ["env.living_reward=0"],
    "the decks' settings": ["env.living_reward=0", "algo.alpha=0.1", "algo.alpha_schedule=constant",
                            "algo.epsilon_schedule=linear", "algo.eps_start=1.0", "algo.eps_end=0.05"],
    "+deck=qlearning-gridworld": ["+deck=qlearning-gridworld"],
}


def run(name: str, seed: int, out: Path) -> dict:
    slug = re.sub(r"[^\w-]+", "_", name)
    run_dir = out / f"{slug}-s{seed}-{time.strftime('%H%M%S')}"
    subprocess.run([sys.executable, "-m", "deeprl.train", "algo=qlearning", "env=gridworld", *CONFIGS[name], f"seed={seed}",
                    "logger=none", "progress=off", f"hydra.run.dir={run_dir}"], check=True, stdout=subprocess.DEVNULL)
    summary = json.loads((run_dir / "summary.json").read_text())
    utilities = summary["utilities"]
    utilities = ast.literal_eval(utilities) if isinstance(utilities, str) else utilities
    gap, cell = max((abs(utilities[str(c)] - v), c) for c, v in DECK.items())
    return {"config": name, "seed": seed, "optimal": summary["optimal_action_fraction"], "gap": gap, "cell": cell,
            "frames": summary["frames"], "seconds": summary["wall_seconds"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", nargs="+", type=int, default=[3, 4, 5, 6, 7])
    parser.add_argument("--out", default="runs/bench-deck-gridworld")
    parser.add_argument("--results", default=None, help="default benchmarks/results/deck-gridworld-<date>.md")
    args = parser.parse_args()
    rows = [run(name, seed, Path(args.out)) for name in CONFIGS for seed in args.seeds]
    measured = provenance([])
    lines = ["| config | seed | states optimal | largest gap to the deck's V* (where) | frames | training s |", "|---|---|---|---|---|---|"]
    lines += [f"| `{r['config']}` | {r['seed']} | {100 * r['optimal']:.0f}% | {r['gap']:.3f} {r['cell']} | {r['frames']} | "
              f"{r['seconds']:.1f} |" for r in rows]
    command = shlex.join(["python", "benchmarks/deck_gridworld.py", *sys.argv[1:]])
    text = f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n" + "\n".join(lines) + "\n"
    path = Path(args.results or f"benchmarks/results/deck-gridworld-{time.strftime('%Y-%m-%d')}.md")
    path.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
