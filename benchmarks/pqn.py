"""PQN beside DQN on MinAtar Breakout, same machine, same sitting: the wall-clock PQN takes to reach
DQN's final evaluation return, beside DQN's own wall-clock to its end; and PQN's time to solve
CartPole.

Breakout: DQN (``configs/tuned/dqn-breakout.yaml``, 500k frames) on ``--dqn-seeds`` and PQN
(``configs/tuned/pqn-breakout.yaml``, 3M frames) on ``--pqn-seeds``, ``--jobs`` runs at a time, one
thread each (so each run has about one core). DQN's target is the mean of its runs' final
evaluations (20 greedy episodes). PQN's time to it is the wall-clock from its run's first logged
scalar to its first periodic evaluation (20 greedy episodes) at or above the target, read from the
TensorBoard events' wall times; DQN's is its whole run's.

CartPole: PQN's tuned config on ``--cartpole-seeds``, to its first confirmed solve.

    python benchmarks/pqn.py --dqn-seeds 1 --pqn-seeds 1 2 3 --cartpole-seeds 1 2 3 4 5 --jobs 2 --out runs/bench-pqn

writes ``pqn.md`` and ``pqn.json`` in a dated directory under ``--out``, headed by the command, date,
machine and versions.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from runner import train_once

from deeprl.bench import provenance

COMMON = ["threads=1", "eval.video=false"]


def evaluations(run: Path) -> list[tuple[float, int, float]]:
    """(seconds since the run's first logged scalar, frames, return) of each periodic evaluation."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(run / "tb"), size_guidance={"scalars": 0})
    events.Reload()
    start = min(e.wall_time for tag in events.Tags()["scalars"] for e in events.Scalars(tag)[:1])
    return [(e.wall_time - start, e.step, e.value) for e in events.Scalars("eval/episode_return")]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dqn-seeds", nargs="+", type=int, default=[1])
    parser.add_argument("--pqn-seeds", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument("--cartpole-seeds", nargs="+", type=int, default=[1, 2, 3, 4, 5])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="runs/bench-pqn")
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    jobs = [("dqn", "breakout", s) for s in args.dqn_seeds] + [("pqn", "breakout", s) for s in args.pqn_seeds]
    jobs += [("pqn", "cartpole", s) for s in args.cartpole_seeds]

    def one(job):
        algo, env, seed = job
        name = f"{algo}-{env}-s{seed}"
        overrides = [*COMMON, *(["eval.stop_on_solve=false"] if env == "breakout" else [])]
        summary, seconds = train_once(algo, env, seed, str(out / "runs"), overrides, name=name)
        print(f"{name}: final {summary['eval_return_mean']:.1f}, {summary['wall_seconds']:.0f} s", flush=True)
        return {"algo": algo, "env": env, "seed": seed, "final": summary["eval_return_mean"], "wall_seconds": summary["wall_seconds"],
                "solve_frames": summary.get("solve_frames"), "solve_seconds": summary.get("solve_seconds"),
                "evaluations": evaluations(out / "runs" / name) if env == "breakout" else None}

    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    command = "python benchmarks/pqn.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    table = results_table(rows)
    (out / "pqn.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n{table}")
    (out / "pqn.json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(table + f"\nwritten: {out / 'pqn.md'}")


def results_table(rows: list[dict]) -> str:
    dqn = [r for r in rows if r["algo"] == "dqn"]
    target = statistics.fmean(r["final"] for r in dqn)
    dqn_seconds = statistics.fmean(r["wall_seconds"] for r in dqn)
    lines = [f"Breakout: DQN's final evaluation return, the target: {target:.1f} (mean of seeds "
             f"{[r['seed'] for r in dqn]}); DQN's wall-clock {dqn_seconds:.0f} s.\n",
             "| PQN seed | first evaluation >= target: frames | its wall-clock, s | share of DQN's | PQN's final, 3M frames | PQN's wall-clock, s |",
             "|---|---|---|---|---|---|"]
    for r in (r for r in rows if r["algo"] == "pqn" and r["env"] == "breakout"):
        reached = next(((t, f) for t, f, v in r["evaluations"] if v >= target), None)
        at = f"{reached[1]} | {reached[0]:.0f} | {reached[0] / dqn_seconds:.2f}" if reached else "- | - | -"
        lines.append(f"| {r['seed']} | {at} | {r['final']:.1f} | {r['wall_seconds']:.0f} |")
    cart = [r for r in rows if r["env"] == "cartpole"]
    lines += ["", "CartPole, PQN's tuned config: first confirmed solve (frames, seconds) and final evaluation:", "",
              "| seed | frames | seconds | final |", "|---|---|---|---|"]
    lines += [f"| {r['seed']} | {r['solve_frames']} | {r['solve_seconds']} | {r['final']:.1f} |" for r in cart]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
