"""Figures from files in run directories only (matplotlib, headless)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Rectangle


def plot_generated(npz: Path, out: Path) -> list[str]:
    """Expert vs generated states from a ``difo generate`` file; returns the panel titles.

    Vector tasks with a maze: (x, y) trajectories over the maze walls (Fig. 5). 1-D tasks: the
    expert pairs and the generated (s, ŝ') pairs as scatters (Fig. 6a–b).
    """
    with np.load(npz, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    titles: list[str] = []
    if "pairs_s" in data:
        fig, axes = plt.subplots(1, 2, figsize=(9, 4), sharex=True, sharey=True)
        for ax, (s, s_next, title) in zip(axes, [
            (data["expert_s"], data["expert_next"], "expert (s, s')"),
            (data["pairs_s"], data["pairs_next"], "generated (s, ŝ')"),
        ], strict=True):
            ax.scatter(s[:, 0], s_next[:, 0], s=2, alpha=0.4)
            ax.set(title=title, xlabel="s", ylabel="s'")
            titles.append(title)
    else:
        n = len(data["expert"])
        fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.4), squeeze=False)
        for i, ax in enumerate(axes[0]):
            for x0, y0, x1, y1 in data["walls"]:
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.75"))
            ax.plot(*data["expert"][i, :, :2].T, label="expert", lw=1.5)
            ax.plot(*data["generated"][i, :, :2].T, "--", label="generated", lw=1.5)
            ax.plot(*data["expert"][i, 0, :2], "ko", ms=4)
            ax.set_aspect("equal")
            ax.set_title(f"trajectory {i}")
            titles.append(f"trajectory {i}")
        axes[0][0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return titles
