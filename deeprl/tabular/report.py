"""What a person looks at after a tabular run: the utility table laid out as the grid, a
utility heatmap with policy arrows (bars for MDPs that are not grids), estimates per arm.

Figures are matplotlib (Agg backend, no display); :meth:`deeprl.run.directory.Run.log_figure` saves each
as a PNG in the run directory and logs it as a TensorBoard image.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402

from deeprl.envs.course import grid_layout  # noqa: E402
from deeprl.envs.mdp import TabularMDP  # noqa: E402

ARROWS = {"up": "↑", "down": "↓", "left": "←", "right": "→", "north": "↑", "south": "↓", "east": "→", "west": "←"}
MAX_LINES = 40  # states printed one per line, at most
# (dx, dy) of an action's arrow in the plot, y up
ARROW_XY = {"up": (0, 1), "down": (0, -1), "left": (-1, 0), "right": (1, 0)}


def is_grid(mdp: TabularMDP) -> bool:
    return all(isinstance(s, tuple) and len(s) == 2 for s in mdp.states)


def utility_table(mdp: TabularMDP, U: torch.Tensor, policy: torch.Tensor | None = None) -> str:
    """U laid out as the grid (top row first), or one line per state; with the policy's actions."""
    if is_grid(mdp):
        text = grid_layout(mdp, U)
        if policy is not None:
            marks = [" " if mdp.terminal[i] else ARROWS.get(mdp.actions[a], mdp.actions[a][0]) for i, a in enumerate(policy.tolist())]
            width = max(x for x, _ in mdp.states)
            height = max(y for _, y in mdp.states)
            rows = []
            for y in range(height, 0, -1):
                rows.append(" ".join(
                    f"{marks[mdp.states.index((x, y))]:>6}" if (x, y) in mdp.states else "  ####" for x in range(1, width + 1)
                ))
            text += "\n\npolicy:\n" + "\n".join(rows)
        return text
    lines = []
    for i, name in enumerate(mdp.states[:MAX_LINES]):
        action = "" if policy is None or mdp.terminal[i] else f"  {mdp.actions[int(policy[i])]}"
        lines.append(f"{str(name):>8}: {U[i].item():8.3f}{action}")
    if mdp.num_states > MAX_LINES:  # Taxi's 500 states, Pac-Man's 794: the table is in summary.json
        lines.append(f"... and {mdp.num_states - MAX_LINES} more states (summary.json: utilities, policy)")
    return "\n".join(lines)


def _grid_axes(mdp: TabularMDP):
    width = max(x for x, _ in mdp.states)
    height = max(y for _, y in mdp.states)
    fig, ax = plt.subplots(figsize=(1.2 * width + 1.5, 1.2 * height + 0.8))
    ax.set_xticks(range(width), [str(x) for x in range(1, width + 1)])
    ax.set_yticks(range(height), [str(y) for y in range(1, height + 1)])
    return fig, ax, width, height


def ink_on(rgba) -> str:
    """Black or white, whichever reads better on a cell of colour ``rgba``: white below a relative
    luminance of 0.179 (WCAG 2's definition; the point where both have the same contrast ratio)."""
    linear = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgba[:3]]
    luminance = 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2]
    return "white" if luminance < 0.179 else "black"


def value_figure(mdp: TabularMDP, U: torch.Tensor, policy: torch.Tensor | None = None, title: str = "U(s)"):
    """Heatmap of U over the grid with an arrow for the policy's action (bar chart off-grid)."""
    U = U.detach().double().cpu()
    if not is_grid(mdp) and mdp.num_states > 40:  # e.g. Taxi's 500 states: a profile, not bars
        fig, ax = plt.subplots(figsize=(8, 3))
        ax.plot(U.numpy(), lw=0.8)
        ax.set_xlabel("state index")
        ax.set_title(title)
        fig.tight_layout()
        return fig
    if not is_grid(mdp):
        fig, ax = plt.subplots(figsize=(max(4.0, 0.6 * mdp.num_states), 3))
        ax.bar([str(s) for s in mdp.states], U.numpy())
        if policy is not None:
            for i, a in enumerate(policy.tolist()):
                if not mdp.terminal[i]:
                    ax.annotate(mdp.actions[a], (i, U[i].item()), ha="center", va="bottom", fontsize=8)
        ax.set_title(title)
        fig.tight_layout()
        return fig
    fig, ax, width, height = _grid_axes(mdp)
    grid = torch.full((height, width), float("nan"))
    for i, (x, y) in enumerate(mdp.states):
        grid[y - 1, x - 1] = U[i]
    image = ax.imshow(grid.numpy(), origin="lower", cmap="RdYlGn")
    fig.colorbar(image, ax=ax, shrink=0.8)
    for i, (x, y) in enumerate(mdp.states):
        ink = ink_on(image.cmap(image.norm(U[i].item())))
        ax.text(x - 1, y - 1 - 0.28, f"{U[i].item():.2f}", ha="center", va="center", fontsize=8, color=ink)
        if policy is not None and not mdp.terminal[i]:
            dx, dy = ARROW_XY.get(mdp.actions[int(policy[i])], (0, 0))
            ax.arrow(x - 1 - 0.18 * dx, y - 1 + 0.1 - 0.18 * dy, 0.3 * dx, 0.3 * dy, head_width=0.12, color=ink)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def arms_figure(estimates: torch.Tensor, q_star: torch.Tensor | None = None, counts: torch.Tensor | None = None,
                title: str = "estimated value per arm"):
    """Estimated value per arm (bars) beside the true values q*(a) (dots), pull counts as labels."""
    estimates = estimates.detach().double().cpu()
    fig, ax = plt.subplots(figsize=(max(4.0, 0.5 * estimates.numel()), 3))
    arms = list(range(estimates.numel()))
    ax.bar(arms, estimates.numpy(), label="estimate Q(a)")
    if q_star is not None:
        ax.scatter(arms, q_star.detach().double().cpu().numpy(), color="black", zorder=3, label="true q*(a)")
    if counts is not None:
        for a, n in enumerate(counts.tolist()):
            ax.annotate(f"{int(n)}", (a, estimates[a].item()), ha="center", va="bottom", fontsize=7)
    ax.set_xticks(arms)
    ax.set_xlabel("arm")
    ax.legend(fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    return fig


def policy_figure(mdp: TabularMDP, probs: torch.Tensor, title: str = "pi(a|s)"):
    """A stochastic policy's action probabilities: per cell an arrow per action, its length the
    probability (grid worlds); per arm bars (a one-state MDP such as the bandit, with the
    expected reward of each arm as dots); stacked bars per state otherwise."""
    probs = probs.detach().double().cpu()
    live = [i for i in range(mdp.num_states) if not mdp.terminal[i]]
    if is_grid(mdp) and all(a in ARROW_XY for a in mdp.actions):
        fig, ax, width, height = _grid_axes(mdp)
        grid = torch.full((height, width), float("nan"))
        for i, (x, y) in enumerate(mdp.states):
            grid[y - 1, x - 1] = probs[i].max() if not mdp.terminal[i] else float("nan")
        image = ax.imshow(grid.numpy(), origin="lower", cmap="Blues", vmin=0, vmax=1)
        fig.colorbar(image, ax=ax, shrink=0.8, label="max_a pi(a|s)")
        for i in live:
            x, y = mdp.states[i]
            for a, name in enumerate(mdp.actions):
                dx, dy = ARROW_XY[name]
                p = probs[i, a].item()
                if p > 0.02:
                    ax.arrow(x - 1, y - 1, 0.42 * p * dx, 0.42 * p * dy, head_width=0.06 + 0.06 * p,
                             length_includes_head=True, color=ink_on(image.cmap(image.norm(grid[y - 1, x - 1].item()))))
        ax.set_title(title)
        fig.tight_layout()
        return fig
    if len(live) == 1:  # the bandit: one decision
        p = probs[live[0]]
        fig, ax = plt.subplots(figsize=(max(4.0, 0.5 * p.numel()), 3))
        ax.bar(range(p.numel()), p.numpy(), label="pi(a)")
        ax.set_xticks(range(p.numel()), [str(a) for a in mdp.actions], rotation=45, fontsize=7)
        ax.set_ylim(0, 1.05)
        expected_reward = (mdp.P[live[0]] * mdp.R[live[0]]).sum(-1)  # q*(a) for the bandit
        twin = ax.twinx()
        twin.scatter(range(p.numel()), expected_reward.double().cpu().numpy(), color="black", zorder=3)
        twin.set_ylabel("expected reward (dots)")
        ax.set_title(title)
        fig.tight_layout()
        return fig
    fig, ax = plt.subplots(figsize=(max(4.0, 0.5 * len(live)), 3))
    bottom = torch.zeros(len(live), dtype=torch.float64)
    labels = [str(mdp.states[i]) for i in live]
    for a, name in enumerate(mdp.actions):
        ax.bar(labels, probs[live, a].numpy(), bottom=bottom.numpy(), label=name)
        bottom += probs[live, a]
    ax.legend(fontsize=7)
    ax.set_title(title)
    fig.tight_layout()
    return fig
