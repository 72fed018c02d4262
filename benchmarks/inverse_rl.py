"""Does inverse RL beat a noisy expert? *Module 4*'s claim: "once you know the reward, you can do
better than the expert".

For each expert noise (the demonstrations' chance of a uniformly random action at each step) and seed,
``maxent_irl`` learns a reward from the noisy expert's episodes and plans on it, and
``behaviour_cloning`` clones the same episodes (``algo.demonstrations``: the IRL run's). Each policy is
scored by the true reward: its exact expected undiscounted return from the start
(``deeprl.tabular.policy_evaluation``, gamma 1), beside the noisy expert's and the optimum's.

    python benchmarks/inverse_rl.py --env gridworld --noise 0 0.2 0.4 0.6 --seeds 10 11 12 13 14 --out runs/bench-irl

writes ``inverse_rl.md`` and ``inverse_rl.json`` in a dated directory under ``--out``, headed by the
command, date, machine and versions. Each run is its own process (the CLI), one after another.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from runner import train_once

from deeprl.bench import provenance


def true_return(env: str, policy: dict[str, str]) -> float | None:
    """The exact expected undiscounted return of a summary's greedy ``policy`` (action name per state)."""
    from deeprl.envs import make_mdp
    from deeprl.tabular.planning import start_value

    mdp = make_mdp(env)
    actions = mdp.available.int().argmax(-1)
    for s, name in policy.items():
        actions[[str(x) for x in mdp.states].index(s)] = mdp.action_index(name)
    return start_value(mdp, actions, 1.0)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="gridworld")
    parser.add_argument("--noise", nargs="+", type=float, default=[0.0, 0.2, 0.4, 0.6])
    parser.add_argument("--seeds", nargs="+", type=int, default=[10, 11, 12, 13, 14])
    parser.add_argument("--episodes", type=int, default=100, help="demonstrated episodes per run")
    parser.add_argument("--out", default="runs/bench-irl")
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for noise in args.noise:
        for seed in args.seeds:
            common = ["threads=1", "eval.video=false", f"algo.expert_episodes={args.episodes}"]
            irl, irl_s = train_once("maxent_irl", args.env, seed, str(out), [*common, f"algo.expert_noise={noise}"])
            # the IRL run's directory: the newest of its name (runner.train_once names it by the time)
            demonstrations = sorted(out.glob(f"maxent_irl-{args.env}-s{seed}-*"))[-1] / "demonstrations"
            bc, bc_s = train_once("behaviour_cloning", args.env, seed, str(out), [*common,
                                  f"algo.demonstrations={demonstrations}"])
            row = {"noise": noise, "seed": seed, "expert": irl["expert_return"], "irl_plan": irl["plan_return"],
                   "bc_greedy": true_return(args.env, bc["policy"]), "optimal": true_return(args.env, _optimal(args.env)),
                   "irl_optimal_actions": irl["optimal_action_fraction"], "bc_optimal_actions": bc["optimal_action_fraction"],
                   "process_seconds": round(irl_s + bc_s, 1)}
            rows.append(row)
            print(json.dumps(row), flush=True)
    command = "python benchmarks/inverse_rl.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    lines = ["| expert noise | seeds | the noisy expert | plan on the IRL reward | behaviour cloning (greedy) | optimal | "
             "IRL beats the expert |", "|---|---|---|---|---|---|---|"]
    for noise in args.noise:
        group = [r for r in rows if r["noise"] == noise]
        mean = lambda k: statistics.fmean(r[k] for r in group if r[k] is not None)  # noqa: E731
        beats = sum(r["irl_plan"] > r["expert"] for r in group)
        lines.append(f"| {noise} | {len(group)} | {mean('expert'):.3f} | {mean('irl_plan'):.3f} | {mean('bc_greedy'):.3f} "
                     f"| {mean('optimal'):.3f} | {beats} of {len(group)} |")
    table = "\n".join(lines) + "\n"
    (out / "inverse_rl.md").write_text(f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n"
                                       "Expected undiscounted return from the start by the true reward (exact), "
                                       f"mean over the seeds; {args.episodes} demonstrated episodes a run.\n\n{table}")
    (out / "inverse_rl.json").write_text(json.dumps({**measured, "rows": rows}, indent=1))
    print(table + f"\nwritten: {out / 'inverse_rl.md'}")


def _optimal(env: str) -> dict[str, str]:
    """Value iteration's policy (gamma 0.9, the course runs' default) as a summary names it."""
    from deeprl.envs import make_mdp
    from deeprl.tabular import value_iteration

    mdp = make_mdp(env)
    _, policy = value_iteration(mdp, 0.9)
    return {str(s): mdp.actions[int(a)] for s, a, t in zip(mdp.states, policy.tolist(), mdp.terminal.tolist()) if not t}


if __name__ == "__main__":
    main()
