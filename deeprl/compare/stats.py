"""The statistics over seeds, with rliable's stratified bootstrap: the final scores' intervals, the
aggregates, the probability of improvement, and the curves' band on a common frame grid."""

from __future__ import annotations

import contextlib
import logging
import statistics
from typing import Any

import numpy as np

from deeprl.compare.runs import RunRecord, method_label
from deeprl.config import ConfigError

REPS = 2000  # bootstrap replications: the intervals' second digit is stable at this count for 3-20 seeds


CI = 0.95


def load_rliable():
    try:
        from rliable import library, metrics
    except ImportError:
        raise ConfigError('deeprl.compare needs rliable: pip install -e ".[compare]"') from None
    return library, metrics


@contextlib.contextmanager
def rliable_seeded(seed: int):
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
    library, _ = load_rliable()
    with rliable_seeded(seed):
        return library.get_interval_estimates(score_dict, func, reps=reps, confidence_interval_size=CI)


def score_table(groups: dict[str, list[RunRecord]], seed: int = 0, normalized: bool = False) -> list[dict]:
    """Per group: final-evaluation IQM, median, mean and optimality gap (below ``env.solved_return``,
    or below 1 when ``normalized``) with 95% stratified-bootstrap intervals, plus the runs' counts,
    time-to-solve and wall-clock."""
    library, metrics = load_rliable()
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
    library, metrics = load_rliable()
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
    library, metrics = load_rliable()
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
    library, metrics = load_rliable()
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
