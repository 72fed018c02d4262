"""What a comparison writes: ``scores.md``, ``scores.csv``, ``scores.json``, the figures and a
TensorBoard image."""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

from deeprl.compare.plots import draw_curves, draw_profile
from deeprl.compare.runs import RETURN_TAGS, RunRecord
from deeprl.compare.stats import aggregate_table, improvement_probabilities, score_table
from deeprl.config import ConfigError
from deeprl.config.files import check_no_links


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
