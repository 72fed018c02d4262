"""MinAtar finals: each algorithm's final evaluation return (20 greedy episodes) and wall-clock on the
pixel games, same seeds, same sitting.

Each run is its tuned config (``configs/tuned/<algo>-<game>.yaml``), over its own budget (its
``total_frames``) or over ``--frames`` for every run, ``--jobs`` runs at a time, one thread each (so each
run has about one core).

    python benchmarks/minatar_finals.py --games asterix seaquest --algos ppo dqn --seeds 1 --jobs 1 --out runs/bench-minatar

writes ``minatar_finals.md`` and ``minatar_finals.json`` in a dated directory under ``--out``, headed by the command,
date, machine and versions; ``--collect DIR`` writes them again from DIR's finished runs.
Each game's table ends with random play (uniform-random actions, 200 episodes): the floor.
``benchmarks/rainbow.py`` is this with Rainbow beside DQN.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pqn import evaluations
from runner import train_once

from deeprl.bench import provenance

COMMON = ["threads=1", "eval.video=false", "eval.stop_on_solve=false"]


def main(argv: list[str] | None = None, *, script: str = "minatar_finals", algos: tuple[str, ...] = ("ppo", "dqn"),
         games: tuple[str, ...] = ("asterix", "seaquest"), frames: int = 0) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--games", nargs="+", default=list(games))
    parser.add_argument("--algos", nargs="+", default=list(algos))
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument("--frames", type=int, default=frames, help="every run's budget (0: each config's own)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default=f"runs/bench-{script}")
    parser.add_argument("--collect", metavar="DIR", help="write the tables from DIR's finished runs (a dated "
                        "directory of an earlier call, stopped or not) instead of training")
    args = parser.parse_args(argv)
    out = Path(args.collect) if args.collect else Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(algo, game, seed) for game in args.games for seed in args.seeds for algo in args.algos]

    def one(job):
        algo, game, seed = job
        name = f"{algo}-{game}-s{seed}"
        if not args.collect:
            budget = [f"total_frames={args.frames}", f"eval.interval_frames={args.frames // 5}"] if args.frames else []
            train_once(algo, game, seed, str(out / "runs"), [*COMMON, *budget], name=name)
        elif not (out / "runs" / name / "summary.json").is_file():
            return None  # not finished
        summary = json.loads((out / "runs" / name / "summary.json").read_text())
        print(f"{name}: final {summary['eval_return_mean']:.1f}, {summary['wall_seconds']:.0f} s", flush=True)
        return {"algo": algo, "game": game, "seed": seed, "final": summary["eval_return_mean"],
                "final_std": summary["eval_return_std"], "wall_seconds": summary["wall_seconds"],
                "frames": summary["frames"],
                "evaluations": [(frames, value) for _, frames, value in evaluations(out / "runs" / name)]}

    with ThreadPoolExecutor(1 if args.collect else args.jobs) as pool:
        rows = [row for row in pool.map(one, jobs) if row is not None]
    rows += [random_play(game) for game in args.games]
    command = f"python benchmarks/{script}.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    table = results_table(rows)
    (out / f"{script}.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n{table}")
    (out / f"{script}.json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(table + f"\nwritten: {out / f'{script}.md'}")


def random_play(game: str, episodes: int = 200, seed: int = 12345) -> dict:
    """Uniform-random actions' mean return on ``game`` (each of ``episodes`` copies' first episode): what
    a policy that learned nothing scores, the floor each final is read against."""
    import torch

    from deeprl.envs import make_env
    from deeprl.run.evaluator import evaluate_policy

    torch.manual_seed(seed)
    returns = evaluate_policy(make_env(game, episodes, seed=seed), None, 10_000).float()
    return {"algo": "random", "game": game, "seed": seed, "final": float(returns.mean()), "final_std": float(returns.std()),
            "wall_seconds": 0.0, "frames": 0, "evaluations": [], "episodes": episodes}


def results_table(rows: list[dict]) -> str:
    lines = ["Final evaluation return (20 greedy episodes) after each run's budget, and wall-clock:", "",
             "| game | algo | frames | seeds | finals | mean | wall-clock, s (mean) |", "|---|---|---|---|---|---|---|"]
    for game in dict.fromkeys(r["game"] for r in rows):
        for algo in dict.fromkeys(r["algo"] for r in rows):
            mine = [r for r in rows if (r["game"], r["algo"]) == (game, algo)]
            if not mine:
                continue
            finals = ", ".join(f"{r['final']:.1f}" for r in mine)
            frames = ", ".join(dict.fromkeys(f"{r['frames']:,}" if r["frames"] else "—" for r in mine))
            lines.append(f"| {game} | {algo} | {frames} | {', '.join(str(r['seed']) for r in mine)} | {finals} | "
                         f"{statistics.fmean(r['final'] for r in mine):.1f} | "
                         f"{statistics.fmean(r['wall_seconds'] for r in mine):.0f} |")
    lines += ["", "Evaluations (frames: return; the last is the final evaluation):", ""]
    lines += [f"- {r['algo']} {r['game']} seed {r['seed']}: " + " · ".join(f"{f / 1e3:.0f}k {v:.1f}" for f, v in r["evaluations"])
              for r in rows if r["evaluations"]]
    lines += ["", "random: uniform-random actions, each of 200 copies' first episode (env seed 12345), the floor."]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
