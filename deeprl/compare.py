"""``python -m deeprl.compare RUN_OR_SWEEP_DIR ...``: many runs -> one comparison, offline, from
the run directories deeprl writes (``config.yaml``, ``summary.json``, and ``tb/`` or ``csv/``).

Runs are grouped by their config minus the seed (and minus what does not change what is learnt:
``resume``, ``progress``, ``threads``, ``checkpoint.*``, ``eval.video*``, ``logger.*``); each group is labelled by
the keys whose values differ between groups. Then, written to ``--out`` (default: the first
directory given, under ``compare/``):

* ``curves.png`` (and the TensorBoard image ``compare/curves`` in ``--out``/tb): a scalar tag
  (``--tag``, default ``eval/episode_return``) per group on a common frame grid, IQM or mean over
  the finished seeds (``--stat``) with a 95% stratified-bootstrap band (rliable), each seed's curve
  faint behind it; a run that stopped on solving keeps its last value to the end of the grid;
* ``scores.md``, ``scores.csv``, ``scores.json``: per group the final evaluation's IQM, median,
  mean and optimality gap (below the env's ``solved_return``) with 95% stratified-bootstrap
  intervals (rliable), runs, seeds, failed runs, the runs solved (as their ``summary.json`` says:
  the final evaluation) and solved during training (a periodic evaluation), time-to-solve (median,
  worst: the first periodic evaluation that solved), frames to solve and wall-clock; and the
  probability that each group improves on each other group (rliable);
* ``profile.png``: rliable's performance profile of the final scores.

Groups on different envs (returns on different scales) get a warning line, one table per env, and
improvement probabilities only between groups of the same env.

Runs that are still going (their ``run.lock`` is held), that crashed (``summary.json`` says
``"crashed": true``) or that stopped without a ``summary.json`` (killed) are listed as such and left
out of the statistics, never dropped silently.

``rliable`` is the ``compare`` extra (``pip install -e ".[compare]"``). rliable pins ``arch<8``,
and arch 7 does not import beside pandas 3, so the extra pins ``pandas<3``.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import json
import logging
import os
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from deeprl.config import ConfigError, flat_keys, load_run_config
from deeprl.config.arguments import OneLineParser
from deeprl.config.files import SUMMARY_FILE, check_no_links, run_dir_holder
from deeprl.config.loggers import CSV_DIR, TB_DIR
from deeprl.untrusted import read_scalars, read_summary

IGNORED_KEYS = ("seed", "resume", "progress", "threads", "checkpoint.", "eval.video", "hydra.", "logger.")
REPS = 2000  # bootstrap replications: the intervals' second digit is stable at this count for 3-20 seeds
CI = 0.95


@dataclass
class RunRecord:
    """One run directory: its resolved config (flattened), summary (None until it finishes) and status."""

    path: Path
    config: dict[str, Any]
    summary: dict | None
    status: str  # finished | diverged | running | crashed
    curve: list[tuple[int, float]] = field(default_factory=list)

    @property
    def seed(self) -> int:
        return int(self.config.get("seed", 0))


def find_runs(dirs: list[Path], skipped: list[str] | None = None) -> list[RunRecord]:
    """Every deeprl run directory at or below ``dirs`` (one holding ``config.yaml`` and ``train.log``).
    A run whose config or summary deeprl did not write as it stands (:func:`deeprl.untrusted.read_summary`)
    is left out, and why (naming the file and the key) appended to ``skipped``."""
    skipped = [] if skipped is None else skipped
    seen, runs = set(), []
    for root in dirs:
        for config_file in sorted(Path(root).rglob("config.yaml")):
            run_dir = config_file.parent.resolve()
            if run_dir in seen or not (run_dir / "train.log").is_file():
                continue
            seen.add(run_dir)
            try:
                runs.append(_read_run(run_dir))
            except ConfigError as err:
                skipped.append(f"{run_dir}: {str(err).removeprefix('directories: ')}")
    return runs


def _read_run(run_dir: Path) -> RunRecord:
    from omegaconf import OmegaConf

    # compare reads a run directory's files and runs none of its code: its config is only labels,
    # read as written (resolve=False: an interpolation is a string here, never expanded)
    loaded = load_run_config(run_dir, key="directories", trust_run_code=True)
    config = {k: tuple(v) if isinstance(v, list) else v  # hashable: groups are keyed by config
              for k, v in flat_keys(OmegaConf.to_container(loaded, resolve=False)).items()}
    seed = config.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ConfigError(f"directories: {run_dir / 'config.yaml'}: seed: expected an integer, got {_show(seed)}")
    summary = read_summary(run_dir / SUMMARY_FILE, "directories") if (run_dir / SUMMARY_FILE).exists() else None
    if summary is not None:
        status = "crashed" if summary.get("crashed") else "diverged" if summary.get("diverged") else "finished"
    else:
        status = "running" if run_dir_holder(run_dir) is not None else "crashed"
    return RunRecord(run_dir, config, summary, status)


def _group_key(config: dict[str, Any]) -> tuple:
    return tuple(sorted((k, v) for k, v in config.items() if not k.startswith(IGNORED_KEYS)))


def group_runs(runs: list[RunRecord]) -> dict[str, list[RunRecord]]:
    """Runs grouped by config minus the seed, in a stable order, each group labelled by its algo
    (``ppo``), its env when the groups span several (``ppo gridworld``), and the keys whose values
    differ between groups of the same algo and env as ``key=value`` (what a sweep varied; not an
    algorithm's own defaults): ``ppo algo.lr=0.01``."""
    groups: dict[tuple, list[RunRecord]] = {}
    for run in runs:
        groups.setdefault(_group_key(run.config), []).append(run)
    configs = {key: dict(key) for key in groups}
    several_envs = len({c.get("env.name") for c in configs.values()}) > 1
    labelled: dict[str, list[RunRecord]] = {}
    for key, config in configs.items():
        peers = [c for c in configs.values() if _same_task(c, config)]
        varied = [k for k in sorted(config) if k not in NAMES and len({_show(c.get(k)) for c in peers}) > 1]
        names = [_show(config.get(k)) for k in (NAMES if several_envs else NAMES[:1])]
        label = " ".join([*names, *(f"{k}={_show(config.get(k))}" for k in varied)])
        labelled[label] = sorted(groups[key], key=lambda r: (r.seed, str(r.path)))
    return dict(sorted(labelled.items()))


def method_label(label: str, env: Any) -> str:
    """A group's label without its env: the method, compared across envs."""
    return " ".join(part for part in label.split(" ") if part != _show(env))


NAMES = ("algo.name", "env.name")


def _same_task(a: dict, b: dict) -> bool:
    return all(a.get(k) == b.get(k) for k in NAMES)


def _show(value: Any) -> str:
    return "[" + ",".join(map(str, value)) + "]" if isinstance(value, tuple) else str(value)


def _logged_scalars(run_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """A run's scalars by tag: from its TensorBoard events (``tb/``) or its CSV files
    (``csv/scalars/<tag>.csv``, logger=csv). W&B and MLflow keep theirs outside the run directory."""
    scalars_dir = run_dir / CSV_DIR / "scalars"
    if scalars_dir.is_dir():
        return {str(path.relative_to(scalars_dir).with_suffix("")): [(step, value) for step, value, _ in
                                                                     read_scalars(path, "directories")]
                for path in sorted(scalars_dir.rglob("*.csv"))}
    if not (run_dir / TB_DIR).is_dir():
        return {}
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    accumulator = EventAccumulator(str(run_dir / TB_DIR), size_guidance={"scalars": 0})
    accumulator.Reload()
    return {tag: [(e.step, e.value) for e in accumulator.Scalars(tag)] for tag in accumulator.Tags().get("scalars", [])}


def read_curves(runs: list[RunRecord], tag: str, skipped: list[str] | None = None) -> bool:
    """Each run's ``tag`` as (frames, value) pairs; one line if no run logged it. False (and a
    warning) when no run has scalars here at all (logger=none, wandb or mlflow): scores only. A run
    whose scalars are not numbers is dropped from ``runs``, and why appended to ``skipped``."""
    tags: set[str] = set()
    for run in list(runs):
        try:
            logged = _logged_scalars(run.path)
        except ConfigError as err:
            (skipped if skipped is not None else []).append(f"{run.path}: {str(err).removeprefix('directories: ')}")
            runs.remove(run)
            continue
        tags.update(logged)
        run.curve = logged.get(tag, [])
    if not tags:
        print("deeprl.compare: warning: no run kept its scalars in its directory (logger=none, wandb or mlflow): "
              "final scores only, no curves", file=sys.stderr)
        return False
    if not any(run.curve for run in runs):
        raise ConfigError(f"--tag: no run logged {tag!r}; the runs logged: {', '.join(sorted(tags)) or 'nothing'}")
    return True


# ---- normalisation (deeprl.references) ----------------------------------------------------

NORMALIZATIONS = ("random,optimal",)
RETURN_TAGS = ("eval/episode_return", "train/episode_return")  # the curves --normalize rescales


def _env_keys(config: dict[str, Any]) -> dict[str, Any]:
    return {k[len("env."):]: list(v) if isinstance(v, tuple) else v for k, v in config.items() if k.startswith("env.")}


def normalize_runs(runs: list[RunRecord], tag: str) -> dict[str, dict]:
    """Rescale each run's final return (and its curve, for a return tag) to ``(R - random) /
    (optimal - random)`` with its env's references (:mod:`deeprl.references`); the raw return stays
    in the summary as ``eval_return_raw``. Returns the references by env name."""
    from deeprl.references import reference_scores

    found: dict[str, dict] = {}
    by_keys: dict[str, dict] = {}
    for run in runs:
        keys = _env_keys(run.config)
        cache = json.dumps(keys, sort_keys=True, default=str)
        if cache not in by_keys:
            try:
                by_keys[cache] = reference_scores(keys)
            except ValueError as err:
                raise ConfigError(f"--normalize: {err}") from None
        ref = by_keys[cache]
        low, span = ref["random"], ref["optimal"] - ref["random"]
        if abs(span) <= 1e-6 * max(1.0, abs(ref["optimal"])):
            raise ConfigError(f"--normalize: on {keys['name']} random play and the reference score coincide "
                              f"({low:.6g}): normalised scores would divide by zero")
        found.setdefault(str(keys["name"]), ref)
        if run.summary is not None and run.summary.get("eval_return_mean") is not None:
            raw = run.summary["eval_return_mean"]
            run.summary = {**run.summary, "eval_return_raw": raw, "eval_return_mean": (raw - low) / span}
        if tag in RETURN_TAGS:
            run.curve = [(step, (value - low) / span) for step, value in run.curve]
    return found


# ---- statistics (rliable) -----------------------------------------------------------------


def _rliable():
    try:
        from rliable import library, metrics
    except ImportError:
        raise ConfigError('deeprl.compare needs rliable: pip install -e ".[compare]"') from None
    return library, metrics


@contextlib.contextmanager
def _rliable_seeded(seed: int):
    """Around a call into rliable: NumPy's global RNG seeded (rliable's StratifiedBootstrap draws its
    resamples from it, ``np.random.choice`` in ``update_indices``, not from the ``random_state`` it
    takes), and the process's logging as it was (rliable logs through the ``logging`` module's
    functions, whose first call attaches a stderr handler to the root logger). Both restored after."""
    saved, handlers = np.random.get_state(), list(logging.root.handlers)
    np.random.seed(seed)
    try:
        yield
    finally:
        np.random.set_state(saved)
        for handler in [h for h in logging.root.handlers if h not in handlers]:
            logging.root.removeHandler(handler)


def interval_estimates(score_dict: dict, func, reps: int = REPS, seed: int = 0) -> tuple[dict, dict]:
    """rliable's stratified-bootstrap point estimates and 95% intervals, reproducible."""
    library, _ = _rliable()
    with _rliable_seeded(seed):
        return library.get_interval_estimates(score_dict, func, reps=reps, confidence_interval_size=CI)


def score_table(groups: dict[str, list[RunRecord]], seed: int = 0, normalized: bool = False) -> list[dict]:
    """Per group: final-evaluation IQM, median, mean and optimality gap (below ``env.solved_return``,
    or below 1 when ``normalized``) with 95% stratified-bootstrap intervals, plus the runs' counts,
    time-to-solve and wall-clock."""
    library, metrics = _rliable()
    rows = []
    for label, runs in groups.items():
        done = [r for r in runs if r.status == "finished"]
        row = {"group": label, "env": runs[0].config.get("env.name"), "runs": len(runs), "seeds": len({r.seed for r in runs}),
               "failed": sum(r.status in ("crashed", "diverged") for r in runs),
               "running": sum(r.status == "running" for r in runs), **_solve_stats(done)}
        if done:
            scores = np.array([[r.summary["eval_return_mean"]] for r in done])  # [runs, 1 task]
            gap_to = 1.0 if normalized else runs[0].config.get("env.solved_return")
            # the median over runs: rliable's aggregate_median is the median of the per-task means,
            # which for one env is the mean
            funcs = {"iqm": metrics.aggregate_iqm, "median": np.median, "mean": metrics.aggregate_mean}
            if gap_to is not None:
                funcs["optimality_gap"] = lambda s, g=float(gap_to): metrics.aggregate_optimality_gap(s, gamma=g)
            for name, func in funcs.items():
                point, interval = interval_estimates({label: scores}, lambda s, f=func: np.array([f(s)]), seed=seed)
                row[name] = float(point[label][0])
                row[f"{name}_ci"] = [float(interval[label][0][0]), float(interval[label][1][0])]
        rows.append(row)
    return rows


def aggregate_table(groups: dict[str, list[RunRecord]], seed: int = 0) -> dict[str, Any]:
    """Normalised scores pooled over envs, rliable's way: per method (a group's label without its env:
    the algorithm and the keys a sweep varied; each env's tuned keys belong to the method), a
    [runs, envs] matrix over the envs every method ran, its first n seeds on each (n the fewest
    any of them has), then IQM, median, mean and optimality gap with stratified-bootstrap intervals
    (resampling runs within each env)."""
    library, metrics = _rliable()
    methods: dict[str, dict[str, list[float]]] = {}
    for label, runs in groups.items():
        config = runs[0].config
        method = method_label(label, config.get("env.name"))
        finals = [r.summary["eval_return_mean"] for r in sorted(runs, key=lambda r: r.seed) if r.status == "finished"]
        if finals:
            methods.setdefault(method, {})[str(config.get("env.name"))] = finals
    if not methods:
        return {"envs": [], "runs_per_env": 0, "methods": []}
    envs = sorted(set.intersection(*(set(per_env) for per_env in methods.values())))
    if not envs:
        return {"envs": [], "runs_per_env": 0, "methods": []}
    n = min(len(per_env[e]) for per_env in methods.values() for e in envs)
    matrices = {m: np.array([per_env[e][:n] for e in envs]).T for m, per_env in methods.items()}  # [n, envs]
    funcs = {"iqm": metrics.aggregate_iqm, "median": metrics.aggregate_median, "mean": metrics.aggregate_mean,
             "optimality_gap": metrics.aggregate_optimality_gap}
    rows = [{"method": name} for name in matrices]
    for metric, func in funcs.items():
        point, interval = interval_estimates(matrices, lambda s, f=func: np.array([f(s)]), seed=seed)
        for row in rows:
            row[metric] = float(point[row["method"]][0])
            row[f"{metric}_ci"] = [float(interval[row["method"]][0][0]), float(interval[row["method"]][1][0])]
    return {"envs": envs, "runs_per_env": n, "methods": rows}


def _solve_stats(runs: list[RunRecord]) -> dict[str, Any]:
    """The runs solved, as their ``summary.json`` says (``solved``: the final evaluation on fresh
    episodes reached ``env.solved_return``; on a course MDP, a greedy policy optimal everywhere);
    the runs with a periodic evaluation that solved during training; and from those evaluations the
    time-to-solve (median and worst over the runs, None unless every run solved during training),
    frames to solve; wall-clock."""
    seconds = [r.summary.get("solve_seconds") for r in runs]
    frames = [r.summary.get("solve_frames") for r in runs]
    all_solved = bool(runs) and None not in seconds
    return {
        "solved_runs": sum(r.summary.get("solved") is True for r in runs),
        "solved_in_training_runs": sum(s is not None for s in seconds),
        "solve_seconds_median": statistics.median(seconds) if all_solved else None,
        "solve_seconds_worst": max(seconds) if all_solved else None,
        "solve_frames_median": statistics.median(frames) if all_solved else None,
        "wall_seconds_median": statistics.median([r.summary["wall_seconds"] for r in runs]) if runs else None,
    }


def improvement_probabilities(groups: dict[str, list[RunRecord]], seed: int = 0) -> list[dict]:
    """P(X > Y) for every pair of groups on their final scores, with a 95% interval (rliable)."""
    library, metrics = _rliable()
    finals = {label: np.array([[r.summary["eval_return_mean"]] for r in runs if r.status == "finished"])
              for label, runs in groups.items()}
    out = []
    labels = [label for label, scores in finals.items() if len(scores)]
    env = {label: groups[label][0].config.get("env.name") for label in labels}
    for i, x in enumerate(labels):  # P(Y > X) = 1 - P(X > Y) (ties count one half): one order per pair
        for y in labels[i + 1:]:
            if env[x] != env[y]:  # returns of different envs are not on one scale
                continue
            scores_x, scores_y = finals[x], finals[y]
            pair = f"{x} > {y}"
            point, interval = interval_estimates(
                {pair: [scores_x, scores_y]}, lambda a, b: np.array([metrics.probability_of_improvement(a, b)]), seed=seed)
            out.append({"x": x, "y": y, "probability": float(point[pair][0]),
                        "ci": [float(interval[pair][0][0]), float(interval[pair][1][0])]})
    return out


def curve_statistics(runs: list[RunRecord], stat: str, points: int = 50, seed: int = 0) -> dict[str, np.ndarray]:
    """The group's curves on a common frame grid up to the longest run, every seed counted at every
    point: a run that stopped early (on solving) keeps its last evaluation from there on, as
    ``np.interp`` holds the end values. Returns ``frames``, each seed's ``values`` [seeds, points],
    the ``stat`` and its 95% stratified-bootstrap band ``low``/``high`` (rliable)."""
    library, metrics = _rliable()
    curves = [np.array(r.curve, dtype=float) for r in runs if r.curve]
    end = max(c[-1, 0] for c in curves)
    start = min(c[0, 0] for c in curves)
    frames = np.linspace(start, end, points) if end > start else np.array([end])
    values = np.stack([np.interp(frames, c[:, 0], c[:, 1]) for c in curves])  # [seeds, points]
    aggregate = metrics.aggregate_iqm if stat == "iqm" else metrics.aggregate_mean

    def per_point(scores: np.ndarray) -> np.ndarray:  # scores [seeds, 1 task, points]
        return np.array([aggregate(scores[..., i]) for i in range(scores.shape[-1])])

    point, interval = interval_estimates({"curve": values[:, None, :]}, per_point, reps=max(200, REPS // 10), seed=seed)
    return {"frames": frames, "values": values, "stat": point["curve"], "low": interval["curve"][0],
            "high": interval["curve"][1]}


# ---- figures and tables -------------------------------------------------------------------


def draw_curves(groups: dict[str, list[RunRecord]], tag: str, stat: str):
    """The figure of every group's curve (stat and band), each seed faint behind it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, (label, runs) in enumerate(groups.items()):
        finished = [r for r in runs if r.status == "finished" and r.curve]  # a live run's curve is not its last word
        if not finished:
            continue
        c = curve_statistics(finished, stat)
        color = f"C{i % 10}"
        name = f"{label} ({len(c['values'])} seeds)"
        if len(c["frames"]) == 1:  # one evaluation: a line of one point draws nothing, so a marker and its interval
            ax.errorbar(c["frames"], c["stat"], yerr=[c["stat"] - c["low"], c["high"] - c["stat"]], fmt="o",
                        color=color, capsize=3, label=name)
            continue
        for seed_curve in c["values"]:
            ax.plot(c["frames"], seed_curve, color=color, alpha=0.15, linewidth=0.8)
        ax.fill_between(c["frames"], c["low"], c["high"], color=color, alpha=0.25)
        ax.plot(c["frames"], c["stat"], color=color, label=name)
    ax.set_xlabel("frames")
    ax.set_ylabel(f"{tag} ({stat.upper() if stat == 'iqm' else stat}, 95% CI)")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def draw_profile(groups: dict[str, list[RunRecord]], score: str = "final evaluation return"):
    """rliable's performance profile: the fraction of each group's runs with a final score above tau."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    library, _ = _rliable()
    from rliable import plot_utils

    finals = {label: np.array([[r.summary["eval_return_mean"]] for r in runs if r.status == "finished"])
              for label, runs in groups.items()}
    finals = {k: v for k, v in finals.items() if len(v)}
    every = np.concatenate([v.ravel() for v in finals.values()])
    taus = np.linspace(every.min(), every.max(), 101)
    with _rliable_seeded(0):
        profiles, cis = library.create_performance_profile(finals, taus, reps=REPS)
    fig, ax = plt.subplots(figsize=(7, 4))
    plot_utils.plot_performance_profiles(profiles, taus, performance_profile_cis=cis, ax=ax,
                                         colors=_colors(finals, plot_utils.sns.color_palette("colorblind")),
                                         xlabel=f"{score} $\\tau$")
    ax.legend(list(finals), fontsize=7)
    fig.tight_layout()
    return fig


def _colors(labels, palette) -> dict:
    return {label: palette[i % len(palette)] for i, label in enumerate(labels)}  # more groups than colours: reused


def _interval(row: dict, name: str, digits: int = 1) -> str:
    if name not in row:
        return "—"
    low, high = row[f"{name}_ci"]
    return f"{row[name]:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def _maybe(value, digits: int = 1) -> str:
    return "—" if value is None else f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def markdown(rows: list[dict], probabilities: list[dict], runs: list[RunRecord], normalized: dict | None = None,
             aggregate: dict | None = None) -> str:
    """The scores table (one per env when the groups' envs differ and are not normalised), the
    normalised scores pooled over envs, the references, the pairs, the runs left out."""
    envs = sorted({str(r["env"]) for r in rows})
    lines: list[str] = []
    if normalized:
        lines += ["Scores normalised: (return - random) / (reference - random), per env (deeprl.references).", ""]
        lines += _score_lines(rows) + [""]
        if aggregate and aggregate["envs"]:
            lines += [f"Over envs ({', '.join(aggregate['envs'])}; the first {aggregate['runs_per_env']} seeds of each):", "",
                      "| method | IQM [95% CI] | median | mean | optimality gap |", "|---|---|---|---|---|"]
            lines += [f"| {m['method']} | {_interval(m, 'iqm', 3)} | {_interval(m, 'median', 3)} | "
                      f"{_interval(m, 'mean', 3)} | {_interval(m, 'optimality_gap', 3)} |" for m in aggregate["methods"]]
            lines += [""]
        lines += ["| env | random | reference | reference from |", "|---|---|---|---|"]
        lines += [f"| {env} | {ref['random']:.4g} | {ref['optimal']:.4g} | {ref['source']} |"
                  for env, ref in sorted(normalized.items())] + [""]
    for env in [] if normalized else envs:
        if len(envs) > 1:
            lines += [f"### {env}", ""]
        lines += _score_lines([r for r in rows if str(r["env"]) == env]) + [""]
    if probabilities:
        lines += ["| X | Y | P(X > Y) [95% CI] |", "|---|---|---|"]
        lines += [f"| {p['x']} | {p['y']} | {p['probability']:.2f} [{p['ci'][0]:.2f}, {p['ci'][1]:.2f}] |"
                  for p in probabilities] + [""]
    unfinished = [r for r in runs if r.status != "finished"]
    if unfinished:
        lines += ["Not in the statistics:", ""] + [f"- {r.path}: {r.status}" for r in unfinished]
    return "\n".join(lines).rstrip("\n") + "\n"


def _score_lines(rows: list[dict]) -> list[str]:
    digits = 3 if any(r.get("normalized") for r in rows) else 1
    lines = ["| group | runs | seeds | failed | running | IQM [95% CI] | median | mean | optimality gap | "
             "solved (final evaluation) | solved in training | time to solve s (median, worst) | frames to solve | "
             "wall-clock s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['group']} | {r['runs']} | {r['seeds']} | {r['failed']} | {r['running']} | "
                     f"{_interval(r, 'iqm', digits)} | {_interval(r, 'median', digits)} | {_interval(r, 'mean', digits)} | "
                     f"{_interval(r, 'optimality_gap', digits)} | {r['solved_runs']}/{r['runs']} | "
                     f"{r['solved_in_training_runs']}/{r['runs']} | "
                     f"{_maybe(r['solve_seconds_median'])}, {_maybe(r['solve_seconds_worst'])} | "
                     f"{_maybe(r['solve_frames_median'])} | {_maybe(r['wall_seconds_median'])} |")
    return lines


def write_outputs(out: Path, groups, runs, tag: str, stat: str, normalized: dict | None = None,
                  curves: bool = True) -> dict:
    """Every figure and table of the comparison in ``out``; returns the JSON written. ``normalized``:
    the references by env the scores were normalised with."""
    from torch.utils.tensorboard import SummaryWriter

    if out.is_symlink():
        raise ConfigError(f"--out: {out} is a symbolic link (to {os.readlink(out)}); deeprl.compare writes only into "
                          "a directory of its own, never through a link: remove it or give --out")
    out.mkdir(parents=True, exist_ok=True)
    check_no_links(out, "--out")  # its files are rewritten: none may lead elsewhere
    rows, probabilities = score_table(groups, normalized=bool(normalized)), improvement_probabilities(groups)
    for row in rows:
        row["normalized"] = bool(normalized)
    aggregate = aggregate_table(groups) if normalized else None
    if curves:
        figure = draw_curves(groups, tag if not normalized or tag not in RETURN_TAGS else f"{tag}, normalised", stat)
        figure.savefig(out / "curves.png", dpi=120)
        with SummaryWriter(str(out / "tb")) as writer:
            writer.add_figure("compare/curves", figure)
    if any(r.get("iqm") is not None for r in rows):
        draw_profile(groups, "normalised final score" if normalized else "final evaluation return").savefig(
            out / "profile.png", dpi=120)
    (out / "scores.md").write_text(markdown(rows, probabilities, runs, normalized, aggregate))
    fields = [k for k in rows[0] if not k.endswith("_ci")]
    with open(out / "scores.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    result = {"tag": tag, "stat": stat, "normalized": normalized or None, "over_envs": aggregate,
              "groups": rows, "probability_of_improvement": probabilities,
              "runs": [{"path": str(r.path), "group": g, "seed": r.seed, "status": r.status}
                       for g, rs in groups.items() for r in rs]}
    (out / "scores.json").write_text(json.dumps(result, indent=2))
    return result


# ---- the command --------------------------------------------------------------------------


def latest_sweep(root: Path = Path("multirun")) -> Path:
    """The newest Hydra sweep directory (``multirun/<date>/<time>``)."""
    sweeps = sorted(p for p in root.glob("*/*") if p.is_dir())
    if not sweeps:
        raise ConfigError(f"--latest: expected a sweep under {root}/ (python -m deeprl.train -m ...), found none")
    return sweeps[-1]


def compare(dirs: list[Path], tag: str = "eval/episode_return", stat: str = "iqm", out: Path | None = None,
            normalize: str | None = None) -> dict:
    """Compare the runs below ``dirs``; writes everything to ``out`` and returns the summary.
    ``normalize="random,optimal"`` rescales returns by each env's references first."""
    if normalize is not None and normalize not in NORMALIZATIONS:
        raise ConfigError(f"--normalize: expected {' or '.join(NORMALIZATIONS)}, got {normalize!r}")
    missing = [str(d) for d in dirs if not Path(d).is_dir()]
    if missing:
        raise ConfigError(f"directories: expected run or sweep directories, got {', '.join(missing)} (not found)")
    skipped: list[str] = []
    runs = find_runs(dirs, skipped)
    curves = read_curves(runs, tag, skipped) if runs else False  # first: a run whose scalars are not numbers is skipped
    below = ", ".join(map(str, dirs))
    if not runs and skipped:  # one line: the first reason, and how many more
        more = f" (and {len(skipped) - 1} more runs)" if len(skipped) > 1 else ""
        raise ConfigError(f"directories: no run below {below} reads as deeprl wrote it: {skipped[0]}{more}")
    if not runs:
        raise ConfigError(f"directories: no deeprl runs (config.yaml and train.log) below {below}")
    for why in skipped:
        print(f"deeprl.compare: skipped {why}", file=sys.stderr)
    groups = group_runs(runs)
    envs = {r.config.get("env.name") for r in runs}
    if len(envs) > 1 and normalize is None:
        print(f"deeprl.compare: warning: the groups train on different envs ({', '.join(sorted(map(str, envs)))}) "
              "and their returns are not normalised: one table per env, pairs within an env", file=sys.stderr)
    normalized = normalize_runs(runs, tag) if normalize else None
    return write_outputs(Path(out) if out else Path(dirs[0]) / "compare", groups, runs, tag, stat, normalized, curves)


def main(argv: list[str] | None = None) -> None:
    parser = OneLineParser(prog="python -m deeprl.compare", description=__doc__.split("\n\n")[0],
                           formatter_class=argparse.RawDescriptionHelpFormatter, label="deeprl.compare")
    parser.add_argument("dirs", nargs="*", type=Path, help="run or sweep directories (every run below them)")
    parser.add_argument("--latest", action="store_true", help="the newest sweep under multirun/")
    parser.add_argument("--tag", default="eval/episode_return", help="the TensorBoard scalar to draw")
    parser.add_argument("--stat", default="iqm", choices=["iqm", "mean"], help="the curves' statistic over seeds")
    parser.add_argument("--out", type=Path, default=None, help="where to write (default: <first dir>/compare)")
    parser.add_argument("--normalize", default=None, metavar="random,optimal",
                        help="rescale returns to (R - random) / (reference - random) per env (deeprl.references), "
                             "so that envs share one scale; adds the scores pooled over envs")
    args = parser.parse_args(argv)
    try:
        dirs = [*args.dirs, *([latest_sweep()] if args.latest else [])]
        if not dirs:
            raise ConfigError("directories: expected at least one run or sweep directory, or --latest")
        result = compare(dirs, args.tag, args.stat, args.out, args.normalize)
    except ConfigError as err:
        print(f"deeprl.compare: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
    out = args.out or dirs[0] / "compare"
    written = [name for name in ("curves.png", "profile.png", "scores.md", "scores.csv", "scores.json", "tb/")
               if (out / name).exists()]
    print((out / "scores.md").read_text() + f"\nwritten: {out}/ ({', '.join(written)}): "
          f"{len(result['runs'])} runs in {len(result['groups'])} groups")


if __name__ == "__main__":
    main()
