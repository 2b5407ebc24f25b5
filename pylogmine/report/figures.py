"""The learning report's figures (matplotlib, Agg backend), returned as base64 PNG so the HTML is one file.

Each mirrors one of the thesis' figures: the sweep box plots over teams (Figs 3-2 to 3-5), the cluster plots for the
expert (Fig. 5-4, D-1), the final comparison of feature sets (Fig. 6-1 to 6-6), plus the execution-state FSM.
"""

from __future__ import annotations

import base64
import io
import textwrap
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

LOWER_IS_BETTER = {"mse", "rmse", "mae"}
LABELS = {"mse": "MSE", "rmse": "RMSE", "mae": "MAE", "explained_variance": "explained variance", "r2": "R$^2$",
          "f1": "F1", "precision": "precision", "recall": "recall"}


def to_png(fig: plt.Figure, dpi: int = 80) -> str:
    """The figure as base64 PNG, cropped to what it draws (a legend below the axes is kept, not cut off)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight", pad_inches=0.08)
    plt.close(fig)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


#: below this many teams a box says little: the report draws each team's point instead
MIN_TEAMS_FOR_BOX = 5


def box_over_teams(frame: pd.DataFrame, by: str, metric: str, title: str,
                   order: list[str] | None = None) -> str | None:
    """One box per `by` value (model or feature set) over the teams' scores: in `order` (the feature sets as
    the user listed them, like Fig. 6-1), or best median first (the sweep). With fewer than five teams each
    team's score is a marker of its own instead (a box of two values is a line that hides which team is which)."""
    frame = frame.dropna(subset=[metric])
    if frame.empty:
        return None
    groups = {k: g for k, g in frame.groupby(by, sort=False)}
    ascending = metric in LOWER_IS_BETTER
    if order is None:
        order = sorted(groups, key=lambda k: (np.median(groups[k][metric]) if ascending
                                              else -np.median(groups[k][metric])))
    else:
        order = [k for k in order if k in groups] + [k for k in groups if k not in order]
    teams = sorted(frame["team"].astype(str).unique()) if "team" in frame else []
    points = 0 < len(teams) < MIN_TEAMS_FOR_BOX
    fig, ax = plt.subplots(figsize=(max(6.0, 0.38 * len(order) + 2 + (1.8 if points else 0)), 4.2))
    if points:
        markers = "osD^v"
        cmap = plt.get_cmap("tab10")
        for t, team in enumerate(teams):
            xs, ys = [], []
            for i, key in enumerate(order, 1):
                values = groups[key][groups[key]["team"].astype(str) == team][metric]
                xs += [i + (t - (len(teams) - 1) / 2) * 0.12] * len(values)
                ys += list(values)
            ax.scatter(xs, ys, marker=markers[t % len(markers)], color=cmap(t % 10), s=30, label=team, zorder=3)
        ax.legend(title="team", fontsize=8, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
        ax.set_xlim(0.5, len(order) + 0.5)
        title += f"\n(one point per team: {len(teams)} team{'s' if len(teams) > 1 else ''}, too few for a box)"
    else:
        ax.boxplot([groups[k][metric].to_numpy() for k in order], showmeans=True)
    ax.set_xticks(range(1, len(order) + 1), order, rotation=70 if len(order) > 6 else 20, ha="right", fontsize=8)
    ax.set_ylabel(LABELS.get(metric, metric) + (" (lower is better)" if ascending else " (higher is better)"))
    ax.set_title("\n".join(textwrap.fill(line, 70) for line in title.split("\n")), fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return to_png(fig)


def all_noise(run: Any, algorithm: str) -> bool:
    """Whether an algorithm put every row in noise (-1): no cluster at all, which is a result worth saying."""
    return algorithm in run.labels and run.noise.get(algorithm, 0) == len(run.values) and len(run.values) > 0


def predicted_vs_actual(record: dict[str, Any]) -> str | None:
    """The best model's test predictions against the true values, one panel per target (a regression), or the
    counts of (true, predicted) label pairs (a classification)."""
    y_true, y_pred = record.get("y_test"), record.get("predicted")
    if y_true is None or y_pred is None:
        return None
    targets = list(record.get("targets") or ["target"])
    if record.get("kind") == "classification":
        true, pred = np.asarray(y_true).astype(str), np.asarray(y_pred).astype(str)
        labels = sorted(set(true) | set(pred))
        counts = np.array([[np.sum((true == a) & (pred == b)) for b in labels] for a in labels])
        fig, ax = plt.subplots(figsize=(1.2 + 0.7 * len(labels), 1.0 + 0.6 * len(labels)))
        ax.imshow(counts, cmap="Blues")
        for i in range(len(labels)):
            for j in range(len(labels)):
                ax.text(j, i, str(counts[i, j]), ha="center", va="center", fontsize=9,
                        color="white" if counts[i, j] > counts.max() / 2 else "black")
        ax.set_xticks(range(len(labels)), labels, fontsize=8)
        ax.set_yticks(range(len(labels)), labels, fontsize=8)
        ax.set_xlabel("predicted")
        ax.set_ylabel("true")
        ax.set_title(f"{record['team']}: {record['model']} on {record['feature_set']}", fontsize=9)
        fig.tight_layout()
        return to_png(fig, dpi=100)
    y_true = np.asarray(y_true, dtype="float64").reshape(len(y_true), -1)
    y_pred = np.asarray(y_pred, dtype="float64").reshape(len(y_pred), -1)
    fig, axes = plt.subplots(1, y_true.shape[1], figsize=(3.6 * y_true.shape[1] + 0.4, 3.6), squeeze=False)
    for j, ax in enumerate(axes[0]):
        t, p = y_true[:, j], y_pred[:, j]
        low, high = float(min(t.min(), p.min())), float(max(t.max(), p.max()))
        pad = (high - low) * 0.04 or 1.0
        ax.plot([low - pad, high + pad], [low - pad, high + pad], color="#999", linewidth=0.8, linestyle="--")
        ax.scatter(t, p, s=9, alpha=0.6, color="#1f77b4", edgecolors="none")
        total = float(((t - t.mean()) ** 2).sum())
        r2 = 1 - float(((t - p) ** 2).sum()) / total if total > 0 else float("nan")
        name = targets[j] if j < len(targets) else f"target {j + 1}"
        ax.set_title(f"{name}: R$^2$ {r2:.3f}, {len(t)} test rows", fontsize=9)
        ax.set_xlabel(f"actual {name}", fontsize=8)
        ax.set_ylabel(f"predicted {name}", fontsize=8)
        ax.set_xlim(low - pad, high + pad)
        ax.set_ylim(low - pad, high + pad)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle(f"{record['team']} ({record['role']}): {record['model']} on {record['feature_set']}", fontsize=10)
    fig.tight_layout()
    return to_png(fig, dpi=100)


def importance_bars(record: dict[str, Any]) -> str | None:
    """The best model's permutation importances (score drop when a feature is shuffled), largest on top."""
    rows = record.get("importances")
    if not rows:
        return None
    rows = rows[::-1]
    fig, ax = plt.subplots(figsize=(6.4, 0.9 + 0.28 * len(rows)))
    ax.barh(range(len(rows)), [r["importance"] for r in rows], xerr=[r["std"] for r in rows], color="#4c72b0",
            error_kw={"elinewidth": 0.8, "capsize": 2})
    ax.set_yticks(range(len(rows)), [r["feature"] for r in rows], fontsize=8)
    metric = "R$^2$" if record.get("kind") != "classification" else "accuracy"
    ax.set_xlabel(f"drop of the test {metric} when the feature is shuffled", fontsize=8)
    ax.set_title(f"{record['team']}: top {len(rows)} features of {record['model']}", fontsize=9)
    ax.axvline(0, color="#666", linewidth=0.6)
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    return to_png(fig, dpi=100)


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
        if all_noise(run, algorithm):
            ax.text(0.5, 0.5, "every point is noise:\nno cluster found", ha="center", va="center", fontsize=9,
                    color="#a33", transform=ax.transAxes, bbox={"facecolor": "white", "alpha": 0.85,
                                                                 "edgecolor": "#a33"})
        else:  # in the title, where no point hides it
            found = run.n_clusters[algorithm]
            ax.set_title(f"{algorithm}: {found} cluster{'' if found == 1 else 's'}"
                         + (f", {run.noise[algorithm]} noise" if run.noise[algorithm] else ""), fontsize=9)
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
    """P(next state | state) as a heatmap, each non-empty cell written with its probability and its count; each
    row's label carries its total, so a reader sees how much a row's probabilities rest on."""
    names, probabilities = state["states"], np.asarray(state["probabilities"])
    counts = np.asarray(state["counts"])
    n = len(names)
    size = max(4.5, 0.62 * n + 2.5)
    fig, ax = plt.subplots(figsize=(size + 1.2, size))
    image = ax.imshow(probabilities, cmap="Blues", vmin=0, vmax=1)
    font = 8 if n <= 12 else 6
    ax.set_xticks(range(n), names, rotation=45, ha="right", fontsize=font + 1)
    ax.set_yticks(range(n), [f"{name} ({int(counts[i].sum())})" for i, name in enumerate(names)], fontsize=font + 1)
    for i in range(n):
        for j in range(n):
            if counts[i, j]:
                ax.text(j, i, f"{probabilities[i, j]:.2f}\n{int(counts[i, j])}", ha="center", va="center",
                        fontsize=font, linespacing=0.9, color="white" if probabilities[i, j] > 0.5 else "black")
    ax.set_xlabel("next state")
    ax.set_ylabel("state (transitions from it)")
    ax.set_title(f"{state['team']} ({state['role']}): P(next | state), {state['algorithm']}; "
                 "cells: probability and count", fontsize=10)
    fig.colorbar(image, ax=ax, fraction=0.04, pad=0.02)
    fig.tight_layout()
    return to_png(fig, dpi=100)
