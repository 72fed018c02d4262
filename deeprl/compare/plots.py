"""The figures: the curves per group with their band, and rliable's performance profile."""

from __future__ import annotations

import numpy as np

from deeprl.compare.runs import RunRecord
from deeprl.compare.stats import REPS, curve_statistics, load_rliable, rliable_seeded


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

    library, _ = load_rliable()
    from rliable import plot_utils

    finals = {label: np.array([[r.summary["eval_return_mean"]] for r in runs if r.status == "finished"])
              for label, runs in groups.items()}
    finals = {k: v for k, v in finals.items() if len(v)}
    every = np.concatenate([v.ravel() for v in finals.values()])
    taus = np.linspace(every.min(), every.max(), 101)
    with rliable_seeded(0):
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
