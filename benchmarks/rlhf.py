"""RLHF on CartPole, the decks' three steps: how far does PPO on a learned reward get, against the
number of comparisons the reward model saw, with and without the KL penalty to the supervised policy?

Step 1 runs once: PPO stopped early (``--expert-frames``, a weak expert), then ``behaviour_cloning``
from its episodes: the supervised policy pi_sft. For each number of comparisons, KL coefficient beta
and seed, ``algo=rlhf`` fits a Bradley-Terry reward model on that many comparisons of pi_sft's segments
(a simulated Boltzmann labeller, ``algo.labeller_temperature``) and trains PPO from pi_sft against it
(``configs/tuned/rlhf-cartpole.yaml``: 100k frames). Beside them, PPO from scratch on the true reward
with the same budget. Every policy is scored by the true return (the final evaluation, 20 greedy
episodes).

    python benchmarks/rlhf.py --comparisons 10 30 100 500 --kl 0 0.02 0.1 --seeds 1 2 3 --jobs 2 --out runs/bench-rlhf

writes ``rlhf.md`` and ``rlhf.json`` in a dated directory under ``--out``, headed by the command, date,
machine and versions; ``rlhf.png``, the curves of the true return and of the reward model's, one panel
per number of comparisons; and ``deeprl.compare``'s scores and curves of all the groups
(``compare/``). Each run is its own process (the CLI); ``--jobs`` of them at a time, one thread each.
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


def supervised_policy(out: Path, expert_frames: int, episodes: int) -> tuple[Path, dict]:
    """Step 1 (seed 0, held apart from the reported seeds): a weak PPO expert and its clone."""
    train_once("ppo", "cartpole", 0, str(out), [*COMMON, f"total_frames={expert_frames}", "eval.stop_on_solve=false"],
               name="step1-expert")
    clone, _ = train_once("behaviour_cloning", "cartpole", 0, str(out), [*COMMON, f"algo.expert={out / 'step1-expert'}",
                          f"algo.expert_episodes={episodes}"], name="step1-sft")
    return out / "step1-sft", clone


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--comparisons", nargs="+", type=int, default=[10, 30, 100, 500])
    parser.add_argument("--kl", nargs="+", type=float, default=[0.0, 0.02, 0.1])
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2, 3])
    parser.add_argument("--expert-frames", type=int, default=6144, help="PPO's budget for the weak expert")
    parser.add_argument("--episodes", type=int, default=10, help="the expert's episodes behaviour cloning copies")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="runs/bench-rlhf")
    args = parser.parse_args(argv)
    out = Path(args.out) / time.strftime("%Y-%m-%d_%H-%M-%S")
    out.mkdir(parents=True, exist_ok=True)
    sft, clone = supervised_policy(out, args.expert_frames, args.episodes)
    print(f"supervised policy: true return {clone['eval_return_mean']:.1f}", flush=True)

    jobs = [("rlhf", seed, [f"algo.sft={sft}", f"algo.comparisons={n}", f"algo.kl_coef={kl}"], f"rlhf-n{n}-kl{kl}-s{seed}")
            for n in args.comparisons for kl in args.kl for seed in args.seeds]
    jobs += [("ppo", seed, ["total_frames=100000", "eval.stop_on_solve=false"], f"ppo-s{seed}") for seed in args.seeds]

    def one(job):
        algo, seed, overrides, name = job
        summary, seconds = train_once(algo, "cartpole", seed, str(out / "runs"), [*COMMON, *overrides], name=name)
        print(f"{name}: true return {summary['eval_return_mean']:.1f} ({seconds:.0f} s)", flush=True)
        return name, summary, seconds

    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(one, jobs))
    rows = [{"run": name, "seed": int(name.rsplit("-s", 1)[1]), "true_return": s["eval_return_mean"],
             **{k: s.get(f"reward_model_{k}") for k in ("comparisons", "test_accuracy", "return_correlation", "segment_frames")},
             "kl_coef": float(name.split("-kl")[1].split("-s")[0]) if name.startswith("rlhf") else None,
             "process_seconds": round(t, 1)} for name, s, t in results]
    command = "python benchmarks/rlhf.py " + " ".join(sys.argv[1:] if argv is None else argv)
    measured = {**provenance([]), "command": command}
    table = results_table(rows, args.comparisons, args.kl)
    (out / "rlhf.md").write_text(
        f"# {command}\n\n{measured['date']}; {measured['machine']}; {measured['versions']}\n\n"
        f"The supervised policy (step 1: PPO stopped at {args.expert_frames} frames, seed 0, then behaviour cloning "
        f"from {args.episodes} of its episodes) scores {clone['eval_return_mean']:.1f} by the true return. Each row: "
        f"the final evaluation's true return (20 greedy episodes), mean and range over seeds {args.seeds}, 100k "
        "frames of PPO; the reward model's accuracy on held-out comparisons whose true returns differ, and the "
        f"correlation of its segment sums with the true returns.\n\n{table}")
    (out / "rlhf.json").write_text(json.dumps({**measured, "supervised_return": clone["eval_return_mean"], "rows": rows}, indent=1))
    subprocess.run([sys.executable, "-m", "deeprl.compare", str(out / "runs"), "--stat", "mean", "--out", str(out / "compare")],
                   check=True, stdout=subprocess.DEVNULL)
    draw(out / "runs", clone["eval_return_mean"], out / "rlhf.png")
    print(table + f"\nwritten: {out / 'rlhf.md'}")


def mean_curve(runs, tag: str) -> tuple[list[int], list[float]]:
    """The mean over ``runs`` of ``tag`` at each frame count every run logged it."""
    from deeprl.compare import read_curves

    read_curves(runs, tag)
    steps = sorted(set.intersection(*(set(dict(run.curve)) for run in runs)))
    return steps, [statistics.fmean(dict(run.curve)[x] for run in runs) for x in steps]


def draw(runs_dir: Path, supervised: float, path: Path) -> None:
    """One panel per number of comparisons. Top: the true return of the greedy policy (the evaluations)
    for each KL coefficient, beside PPO from scratch and the supervised policy. Bottom: at each KL
    coefficient, the reward model's return of the training episodes (dashed) beside their true return."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from deeprl.compare import find_runs

    runs = [r for r in find_runs([runs_dir]) if r.status == "finished"]
    ppo = [r for r in runs if r.config["algo.name"] == "ppo"]
    rlhf = [r for r in runs if r.config["algo.name"] == "rlhf"]
    counts = sorted({r.config["algo.comparisons"] for r in rlhf})
    kls = sorted({r.config["algo.kl_coef"] for r in rlhf})
    figure, axes = plt.subplots(2, len(counts), figsize=(3.6 * len(counts), 6.4), sharex=True, sharey="row", squeeze=False)
    colours = dict(zip(kls, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    for column, n in enumerate(counts):
        top, bottom = axes[0, column], axes[1, column]
        if ppo:
            top.plot(*mean_curve(ppo, "eval/episode_return"), color="grey", label="PPO on the true reward")
        top.axhline(supervised, color="black", linestyle=":", label="the supervised policy")
        for kl in kls:
            group = [r for r in rlhf if r.config["algo.comparisons"] == n and r.config["algo.kl_coef"] == kl]
            top.plot(*mean_curve(group, "eval/episode_return"), color=colours[kl], label=f"RLHF, KL beta {kl}")
            bottom.plot(*mean_curve(group, "train/episode_return"), color=colours[kl], label=f"true, beta {kl}")
            bottom.plot(*mean_curve(group, "train/model_return"), color=colours[kl], linestyle="--",
                        label=f"reward model's, beta {kl}")
        top.set_title(f"{n} comparisons")
        bottom.set_xlabel("frames")
    axes[0, 0].set_ylabel("true return (greedy evaluation)")
    axes[1, 0].set_ylabel("training episodes' return")
    axes[0, -1].legend(fontsize="small")
    axes[1, -1].legend(fontsize="x-small")
    figure.suptitle(f"RLHF on CartPole: the mean over {len({r.seed for r in rlhf})} seeds", fontsize="medium")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


def results_table(rows: list[dict], comparisons: list[int], kls: list[float]) -> str:
    lines = ["| comparisons | KL beta | true return, mean (min-max) | solved (>= 475) | reward model accuracy | "
             "correlation with R |", "|---|---|---|---|---|---|"]

    def line(label: str, group: list[dict]) -> str:
        returns = [r["true_return"] for r in group]
        solved = sum(x >= 475 for x in returns)
        accuracy = [r["test_accuracy"] for r in group if r["test_accuracy"] is not None]
        corr = [r["return_correlation"] for r in group if r["return_correlation"] is not None]
        shown = lambda xs: f"{statistics.fmean(xs):.3f}" if xs else "-"  # noqa: E731
        return (f"| {label} | {statistics.fmean(returns):.1f} ({min(returns):.0f}-{max(returns):.0f}) | "
                f"{solved} of {len(group)} | {shown(accuracy)} | {shown(corr)} |")

    for n in comparisons:
        for kl in kls:
            lines.append(line(f"{n} | {kl}", [r for r in rows if r["comparisons"] == n and r["kl_coef"] == kl]))
    lines.append(line("PPO on the true reward, from scratch | -", [r for r in rows if r["kl_coef"] is None]))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
