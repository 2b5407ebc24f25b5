"""Kick positions on a drawn pitch, one panel per team, coloured by the fast-forward label.

Positions are in the kicker's attacking frame (kick_outcome's ax, ay: the team attacks to the right, "top" is
negative y as in the monitor), so the panels of two teams compare directly whichever side each one played on. The
pitch's lines come from the domain's landmarks, so another geometry draws another pitch.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.patches import Arc, Circle, Rectangle

from .figures import to_png

#: rcssserver's geometry, used where the domain file names no landmark
DEFAULT_GEOMETRY = {"pitch_half_length": 52.5, "pitch_half_width": 34.0, "goal_depth": 2.44,
                    "penalty_area_length": 16.5, "penalty_area_half_width": 20.16, "goal_area_length": 5.5,
                    "goal_area_half_width": 9.16, "center_circle_radius": 9.15}


def _geometry(landmarks: dict[str, Any]) -> dict[str, float]:
    return {k: float(landmarks.get(k, v)) if isinstance(landmarks.get(k, v), (int, float)) else v
            for k, v in DEFAULT_GEOMETRY.items()}


def draw_pitch(ax: plt.Axes, landmarks: dict[str, Any], goal_width: float = 14.02) -> None:
    """Touch lines, halfway line, centre circle, penalty and goal areas, penalty arcs and goals, on grass."""
    g = _geometry(landmarks)
    hl, hw = g["pitch_half_length"], g["pitch_half_width"]
    line = {"fill": False, "edgecolor": "white", "linewidth": 1.2}
    ax.add_patch(Rectangle((-hl - 4, -hw - 4), 2 * hl + 8, 2 * hw + 8, facecolor="#5d9c59", edgecolor="none"))
    ax.add_patch(Rectangle((-hl, -hw), 2 * hl, 2 * hw, **line))
    ax.plot([0, 0], [-hw, hw], color="white", linewidth=1.2)
    ax.add_patch(Circle((0, 0), g["center_circle_radius"], **line))
    spot = hl - 11.0
    for sign in (-1, 1):
        x0 = sign * hl
        for length, half in ((g["penalty_area_length"], g["penalty_area_half_width"]),
                             (g["goal_area_length"], g["goal_area_half_width"])):
            ax.add_patch(Rectangle((x0 - length if sign > 0 else x0, -half), length, 2 * half, **line))
        ax.add_patch(Rectangle((x0 if sign > 0 else x0 - g["goal_depth"], -goal_width / 2), g["goal_depth"],
                               goal_width, facecolor="#dddddd", edgecolor="white", linewidth=1.0))
        ax.plot([sign * spot], [0], marker="o", markersize=2, color="white")
        # the arc outside the penalty area: the part of the 9.15 m circle around the spot beyond the area's line
        reach = g["penalty_area_length"] - 11.0
        half_angle = float(np.degrees(np.arccos(min(1.0, reach / g["center_circle_radius"]))))
        centre = 180.0 if sign > 0 else 0.0
        ax.add_patch(Arc((sign * spot, 0), 2 * g["center_circle_radius"], 2 * g["center_circle_radius"],
                         theta1=centre - half_angle, theta2=centre + half_angle, color="white", linewidth=1.2))
    ax.set_xlim(-hl - 4, hl + 4)
    ax.set_ylim(hw + 4, -hw - 4)  # negative y at the top, as the monitor draws it
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def label_colours(labels: list[str]) -> dict[str, Any]:
    """A fixed colour per label, in the order given (the labels come from the data, not from this module)."""
    cmap = plt.get_cmap("tab10")
    return {label: cmap(i % 10) for i, label in enumerate(labels)}


def kick_map(kicks: pd.DataFrame, landmarks: dict[str, Any]) -> str | None:
    """One pitch per team with its kicks as dots coloured by label, and the label counts in the legend."""
    if kicks is None or kicks.empty:
        return None
    kicks = kicks.dropna(subset=["ax", "ay"])
    teams = sorted(kicks["team"].astype(str).unique())
    labels = list(kicks["label"].astype(str).value_counts().index)  # most frequent first
    colours = label_colours(labels)
    goal_width = float(kicks["goal_width"].dropna().iloc[0]) if "goal_width" in kicks and \
        kicks["goal_width"].notna().any() else 14.02
    columns = min(2, len(teams))
    rows = (len(teams) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(6.6 * columns, 5.0 * rows), squeeze=False)
    for ax in axes.ravel()[len(teams):]:
        ax.set_visible(False)
    for ax, team in zip(axes.ravel(), teams):
        draw_pitch(ax, landmarks, goal_width)
        part = kicks[kicks["team"].astype(str) == team]
        for label in labels:
            sel = part[part["label"].astype(str) == label]
            if len(sel):
                ax.scatter(sel["ax"], sel["ay"], s=11, color=colours[label], edgecolors="black", linewidths=0.25,
                           label=f"{label} ({len(sel)})", zorder=3)
        ax.set_title(f"{team}: {len(part)} kicks, attacking to the right", fontsize=10)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=min(4, len(labels)), fontsize=9,
                  frameon=False, handletextpad=0.2, columnspacing=1.0, markerscale=1.6)
    fig.tight_layout()
    return to_png(fig, dpi=100)
