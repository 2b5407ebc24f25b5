"""The learning report's figures (matplotlib, Agg backend), returned as base64 PNG so the HTML is one file.

Each mirrors one of the thesis' figures: the sweep box plots over teams (Figs 3-2 to 3-5), the cluster plots for the
expert (Fig. 5-4, D-1), the final comparison of feature sets (Fig. 6-1 to 6-6), plus the execution-state FSM.
"""

from __future__ import annotations

import base64
import io
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

LOWER_IS_BETTER = {"mse", "rmse", "mae"}
LABELS = {"mse": "MSE", "rmse": "RMSE", "mae": "MAE", "explained_variance": "explained variance", "r2": "R$^2$",
          "f1": "F1", "precision": "precision", "recall": "recall"}


def to_png(fig: plt.Figure) -> str:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=80)
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def box_over_teams(frame: pd.DataFrame, by: str, metric: str, title: str,
                   order: list[str] | None = None) -> str | None:
    """One box per `by` value (model or feature set) over the teams' scores: in `order` (the feature sets as
    the user listed them, like Fig. 6-1), or best median first (the sweep)."""
    frame = frame.dropna(subset=[metric])
    if frame.empty:
        return None
    groups = {k: g[metric].to_numpy() for k, g in frame.groupby(by, sort=False)}
    ascending = metric in LOWER_IS_BETTER
    if order is None:
        order = sorted(groups, key=lambda k: (np.median(groups[k]) if ascending else -np.median(groups[k])))
    else:
        order = [k for k in order if k in groups] + [k for k in groups if k not in order]
    fig, ax = plt.subplots(figsize=(max(6.0, 0.38 * len(order) + 2), 4.2))
    ax.boxplot([groups[k] for k in order], showmeans=True)
    ax.set_xticks(range(1, len(order) + 1), order, rotation=70, ha="right", fontsize=8)
    ax.set_ylabel(LABELS.get(metric, metric) + (" (lower is better)" if ascending else " (higher is better)"))
    ax.set_title(title, fontsize=10)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return to_png(fig)


def cluster_grid(run: Any) -> str:
    """The ten algorithms side by side on one team's mirrored parameters: a scatter for two parameters, a
    stacked histogram for one, coloured by cluster (noise, -1, in grey); a failed algorithm shows its error."""
    from ..learn.clustering import ALGORITHMS

    fig, axes = plt.subplots(2, 5, figsize=(17, 6.4), squeeze=False)
    values = run.values
    cmap = plt.get_cmap("tab10")
    for ax, algorithm in zip(axes.ravel(), ALGORITHMS):
        ax.set_title(algorithm, fontsize=9)
        if algorithm not in run.labels:
            ax.text(0.5, 0.5, "failed:\n" + "\n".join(_wrap(run.errors.get(algorithm, "not run"), 34)),
                    ha="center", va="center", fontsize=7, transform=ax.transAxes)
            ax.set_xticks([])
            ax.set_yticks([])
            continue
        labels = run.labels[algorithm]
        clusters = sorted(set(labels.tolist()))
        if values.shape[1] >= 2:
            colours = np.array([(0.83, 0.83, 0.83, 1.0) if k == -1 else cmap(k % 10) for k in labels])
            ax.scatter(values[:, 0], values[:, 1], s=4, alpha=0.6, c=colours, rasterized=True)
            ax.set_xlabel(run.columns[0], fontsize=8)
            ax.set_ylabel(run.columns[1], fontsize=8)
        else:
            data = [values[labels == k, 0] for k in clusters]
            colours = ["lightgrey" if k == -1 else cmap(k % 10) for k in clusters]
            ax.hist(data, bins=36, stacked=True, color=colours)
            ax.set_xlabel(run.columns[0], fontsize=8)
        ax.tick_params(labelsize=7)
        ax.text(0.98, 0.98, f"{run.n_clusters[algorithm]} clusters" + (
            f", {run.noise[algorithm]} noise" if run.noise[algorithm] else ""),
            ha="right", va="top", fontsize=7, transform=ax.transAxes)
    fig.suptitle(f"{run.action}: {run.team} ({run.role}), {len(values)} rows", fontsize=11)
    fig.subplots_adjust(left=0.04, right=0.99, bottom=0.08, top=0.9, wspace=0.28, hspace=0.38)
    return to_png(fig)


def _wrap(text: str, width: int) -> list[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if len(line) + len(word) + 1 > width and line:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return (lines + [line])[:6]


def transition_heatmap(state: dict[str, Any]) -> str:
    names, probabilities = state["states"], np.asarray(state["probabilities"])
    counts = np.asarray(state["counts"])
    size = max(3.5, 0.55 * len(names) + 1.5)
    fig, ax = plt.subplots(figsize=(size + 1, size))
    image = ax.imshow(probabilities, cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    for i in range(len(names)):
        for j in range(len(names)):
            if counts[i, j]:
                ax.text(j, i, f"{probabilities[i, j]:.2f}", ha="center", va="center", fontsize=6,
                        color="white" if probabilities[i, j] > 0.5 else "black")
    ax.set_xlabel("next state")
    ax.set_ylabel("state")
    ax.set_title(f"{state['team']} ({state['role']}): P(next | state), {state['algorithm']}", fontsize=9)
    fig.colorbar(image, ax=ax, fraction=0.046)
    fig.tight_layout()
    return to_png(fig)
