"""Figures from files in run directories only (matplotlib, headless); no training code. The
learning curves can carry the paper's own curves beside each of ours (:mod:`.paper`)."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LogNorm, SymLogNorm
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from matplotlib.ticker import FuncFormatter

from difo_cli.analysis.claims import Aggregate
from difo_cli.analysis.curves import EXPERT, Curve, paper_of
from difo_cli.analysis.stats import seed_std
from difo_cli.files import atomic_write_bytes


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


def plot_reward(npzs: list[Path], out: Path) -> list[str]:
    """Fig. 6: the expert pairs, DIFO's generated pairs (when a run has them) and each run's
    reward over (s, s') with a log colour scale; returns the panel titles."""
    runs = []
    for path in npzs:
        with np.load(path, allow_pickle=False) as z:
            runs.append({k: z[k] for k in z.files})
    panels: list[tuple[str, dict[str, np.ndarray] | None]] = [("expert (s, s')", None)]
    panels += [("generated (s, ŝ')", r) for r in runs if "pairs_s" in r][:1]
    panels += [(str(r["title"]), r) for r in runs]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 3.8), squeeze=False)
    for ax, (title, r) in zip(axes[0], panels, strict=True):
        if r is None:
            ax.scatter(runs[0]["expert_s"][:, 0], runs[0]["expert_next"][:, 0], s=1, alpha=0.3)
        elif title.startswith("generated"):
            ax.scatter(r["pairs_s"][:, 0], r["pairs_next"][:, 0], s=1, alpha=0.5, color="C1")
        else:
            reward, axis = r["reward"], r["axis"]
            norm = (LogNorm(vmin=max(reward.min(), 1e-6), vmax=reward.max()) if reward.min() > 0
                    else SymLogNorm(linthresh=1e-2, vmin=reward.min(), vmax=reward.max()))
            image = ax.pcolormesh(axis, axis, reward, norm=norm, cmap="viridis", shading="auto")
            fig.colorbar(image, ax=ax, fraction=0.046)
        ax.set(title=title[:40], xlabel="s", ylabel="s'")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return [t for t, _ in panels]


LEVEL_STYLES = (":", "-.", (0, (5, 2, 1, 2)), (0, (1, 3)))


def step_label(x: float, _pos: object = None) -> str:
    """Axis ticks for step counts: 250k, 1.5M (raw six-digit ticks run into each other)."""
    for scale, suffix in ((1e6, "M"), (1e3, "k")):
        if abs(x) >= scale:
            return f"{x / scale:g}{suffix}"
    return f"{x:g}"


def _draw_paper(ax: Axes, mine: list[Curve], colours: list[str]) -> int:
    """The paper's mean (dashed) and band of each method the panel shows, in the colour of the
    first curve of that method, lighter, over the panel's x range and never past the paper's
    last point; returns how many it drew."""
    end = max(float(c.steps[-1]) for c in mine)
    drawn = set()
    for c, colour in zip(mine, colours, strict=True):
        match = paper_of(c).curve
        if match is None or (match.panel, match.method) in drawn:
            continue
        x, mean, low, high = match.clipped(end)
        if len(x):
            drawn.add((match.panel, match.method))
            ax.plot(x, mean, color=colour, ls="--", lw=1, alpha=0.6,
                    label=f"paper {match.method} ({match.source}, 5 seeds)")
            ax.fill_between(x, low, high, color=colour, alpha=0.08, lw=0)
    return len(drawn)


def learning_curves_figure(curves: list[Curve], title_prefix: str = "", paper: bool = False) -> Figure:
    """Fig. 3/4 layout: one panel per task (or other key), mean ± 1 std over seeds per curve, the
    expert's level dashed and every other reference level a labelled dotted line. The y label
    names the curves' source (training episodes or eval.csv); a curve read from another source
    than its panel's (BC's evaluations among training-episode curves) says so in the legend, and
    so does one counting another unit on the shared x axis (BC's batches beside env steps).
    ``paper`` adds the paper's curve of each method shown (:func:`_draw_paper`), with the legend
    below the panel, where it covers no band."""
    panels = list(dict.fromkeys(c.panel for c in curves))
    drawn = 0
    width = 4.2 * len(panels) if not paper else max(5.0 * len(panels), 6.4)
    fig, axes = plt.subplots(1, len(panels), figsize=(width, 3.4 if not paper else 5.2), squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=True):
        mine = [c for c in curves if c.panel == panel]
        main = next((c for c in mine if not c.fallback), mine[0])
        colours = []
        for c in mine:
            mean, std = c.values.mean(axis=0), seed_std(c.values)
            notes = ([c.source_text] if c.fallback else []) + (
                [f"x = {c.unit.replace('_', ' ')}"] if c.unit != main.unit else [])
            note = "".join(f", {n}" for n in notes)
            (line,) = ax.plot(c.steps, mean, label=f"{c.label} (n={c.n_seeds}{note})")
            ax.fill_between(c.steps, mean - std, mean + std, color=line.get_color(), alpha=0.2)
            colours.append(line.get_color())
        if paper:
            drawn += _draw_paper(ax, mine, colours)
        levels = dict.fromkeys((name, value) for c in mine for name, value in c.levels.items())
        others = 0
        for name, value in levels:
            if name == EXPERT:
                ax.axhline(value, color="k", ls="--", lw=1, label=name)
            else:
                ax.axhline(value, color="0.35", ls=LEVEL_STYLES[others % len(LEVEL_STYLES)], lw=1.2,
                           label=name)
                others += 1
        what = "success rate" if main.metric == "success" else "return"
        ax.xaxis.set_major_formatter(FuncFormatter(step_label))
        ax.set(title=f"{title_prefix}{panel}", xlabel=main.unit.replace("_", " "),
               ylabel=f"{what} ({'training episodes' if main.source == 'train' else 'evaluation'})")
        if paper:
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
        else:
            ax.legend(fontsize=7)
    sources = {c.source for c in curves}
    what = ("training episodes (last 100, stochastic)" if sources == {"train"}
            else "eval.csv (deterministic evaluations)" if sources == {"eval"}
            else "training episodes; eval.csv where marked")
    bands = "\npaper: its mean dashed, ± 1 std over its 5 seeds light (Fig. 3/4)" if drawn else ""
    fig.suptitle(f"mean ± 1 std over seeds; {what}{bands}", fontsize=9)
    fig.tight_layout()
    return fig


def aggregates_figure(found: list[Aggregate]) -> Figure:
    """Across tasks: the IQM of normalised scores of DIFO and each baseline with their 95%
    intervals (left), and P(DIFO > baseline) with its interval (right)."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 0.6 * len(found) + 1.8), squeeze=True)
    y = np.arange(len(found))
    for offset, (name, pick, colour) in enumerate((("DIFO", lambda a: a.difo_iqm, "C0"),
                                                   ("baseline", lambda a: a.baseline_iqm, "C1"))):
        values = np.array([pick(a) for a in found])
        left.errorbar(values[:, 0], y + (0.15 if offset else -0.15), xerr=[values[:, 0] - values[:, 1],
                      values[:, 2] - values[:, 0]], fmt="o", color=colour, capsize=3, label=name)
    left.set(yticks=y, yticklabels=[f"vs {a.baseline} ({len(a.tasks)} tasks)" for a in found],
             xlabel="IQM of normalised score (random 0, expert 1)")
    left.axvline(0, color="0.6", lw=0.8)
    left.axvline(1, color="k", ls="--", lw=0.8)
    left.legend(fontsize=8, loc="best")
    values = np.array([a.improvement for a in found])
    right.errorbar(values[:, 0], y, xerr=[values[:, 0] - values[:, 1], values[:, 2] - values[:, 0]],
                   fmt="o", color="C2", capsize=3)
    right.axvline(0.5, color="0.6", ls="--", lw=0.8)
    right.set(yticks=y, yticklabels=[f"DIFO > {a.baseline}" for a in found], xlim=(0, 1),
              xlabel="probability of improvement")
    fig.suptitle("across tasks: 95% stratified-bootstrap intervals over seeds", fontsize=9)
    fig.tight_layout()
    return fig


def figure_bytes(fig: Figure, fmt: str) -> bytes:
    """``fig`` as a PNG or PDF file's bytes, with no date in them, so a figure redrawn
    from the same runs is the same file."""
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=120, metadata={"CreationDate": None} if fmt == "pdf" else None)
    return buf.getvalue()


def plot_learning_curves(curves: list[Curve], out_stem: Path, title_prefix: str = "",
                         paper: bool = False) -> list[str]:
    """:func:`learning_curves_figure`, written to ``<out_stem>.png`` and ``.pdf``; returns the
    panel titles (in the curves' order)."""
    fig = learning_curves_figure(curves, title_prefix, paper)
    files = {fmt: figure_bytes(fig, fmt) for fmt in ("png", "pdf")}
    plt.close(fig)
    for fmt, data in files.items():
        atomic_write_bytes(out_stem.with_suffix(f".{fmt}"), data)
    return list(dict.fromkeys(c.panel for c in curves))
