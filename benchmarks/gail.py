"""GAIL from a PPO expert's recorded episodes: the true return it reaches, with each of its two
rewards, beside behaviour cloning of the same episodes (discrete actions) and the expert itself.

For each env: PPO trains the expert (seed 0, its tuned config), ``deeprl.evaluate --record`` writes
``--episodes`` of its greedy episodes, then on each of ``--seeds`` (held apart from the expert's):
``algo=gail`` with ``algo.reward=positive`` (-log(1 - D), Ho & Ermon's) and ``algo.reward=logit``
(log D - log(1 - D)), and on discrete actions ``algo=behaviour_cloning`` from the same episodes. The
env's reward is never trained on; every policy is scored by it (the final evaluation, 20 greedy
episodes).

    python benchmarks/gail.py --envs cartpole pendulum --seeds 1 2 3 --jobs 2 --out runs/bench-gail

writes ``gail.md`` and ``gail.json`` in a dated directory under ``--out``, headed by the command,
date, machine and versions. Each run is its own process (the CLI); ``--jobs`` at a time, one thread each.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from runner import train_once

from deeprl.bench import provenance

COMMON = ["threads=1", "eval.video=false"]
DISCRETE = {"cartpole"}  # behaviour cloning takes discrete actions


def expert(out: Path, env: str, episodes: int) -> tuple[Path, dict]:
    """PPO's tuned run on ``env`` (seed 0) and its recorded episodes."""
    summary, _ = train_once("ppo", env, 0, str(out), COMMON, name=f"{env}-expert")
    run = out / f"{env}-expert"
    subprocess.run([sys.executable, "-m", "deeprl.evaluate", str(run), "--episodes", str(episodes), "--record"], check=True,
                   stdout=subprocess.DEVNULL)
    return run, summary


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["cartpole", "pendulum"])
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument("--episodes", type=int, default=10, help="the expert's recorded episodes")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="runs/bench-gail")
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    experts, jobs = {}, []
    for env in args.envs:
        run, summary = expert(out, env, args.episodes)
        experts[env] = summary["eval_return_mean"]
        print(f"{env} expert: true return {experts[env]:.1f}", flush=True)
        demos = f"algo.demonstrations={run / 'demonstrations'}"
        for seed in args.seeds:
            jobs += [(env, f"gail {form}", "gail", seed, [demos, f"algo.reward={form}"]) for form in ("positive", "logit")]
            if env in DISCRETE:
                jobs.append((env, "behaviour cloning", "behaviour_cloning", seed, [demos, f"algo.expert={run}"]))

    def one(job):
        env, method, algo, seed, overrides = job
        name = f"{env}-{method.replace(' ', '_')}-s{seed}"
        summary, seconds = train_once(algo, env, seed, str(out / "runs"), [*COMMON, *overrides], name=name)
        print(f"{name}: true return {summary['eval_return_mean']:.1f} ({seconds:.0f} s)", flush=True)
        return {"env": env, "method": method, "seed": seed, "true_return": summary["eval_return_mean"],
                "solve_frames": summary.get("solve_frames"), "frames": summary["frames"], "process_seconds": round(seconds, 1)}

    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    command = "python benchmarks/gail.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    lines = ["| env | method | true return, mean (min to max) | first confirmed solve, frames | the expert |", "|---|---|---|---|---|"]
    for env in args.envs:
        for method in dict.fromkeys(r["method"] for r in rows if r["env"] == env):
            group = [r for r in rows if r["env"] == env and r["method"] == method]
            returns = [r["true_return"] for r in group]
            solves = [str(r["solve_frames"]) if r["solve_frames"] is not None else "-" for r in group]
            lines.append(f"| {env} | {method} | {statistics.fmean(returns):.1f} ({min(returns):.1f} to {max(returns):.1f}) | "
                         f"{', '.join(solves)} | {experts[env]:.1f} |")
    table = "\n".join(lines) + "\n"
    (out / "gail.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n"
                                 f"The expert: PPO's tuned run, seed 0; {args.episodes} of its greedy episodes recorded. "
                                 f"Seeds {args.seeds}; the final evaluation's true return (20 greedy episodes).\n\n{table}")
    (out / "gail.json").write_text(json.dumps({**measured, "experts": experts, "rows": rows}, indent=1))
    print(table + f"\nwritten: {out / 'gail.md'}")


if __name__ == "__main__":
    main()
