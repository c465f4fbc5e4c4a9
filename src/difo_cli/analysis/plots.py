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
from difo_cli.runfiles.files import atomic_write_bytes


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


# Our curves' styles: ten colours, then the same ten with another line style (the paper's
# curves are thin dashed lines in the colour of the row they are compared with).
STYLES = tuple((f"C{i}", ls) for ls in ("-", "-.", ":", (0, (8, 2))) for i in range(10))


def _draw_paper(ax: Axes, mine: list[Curve], colours: list[str]) -> tuple[int, list[float]]:
    """The paper's mean (dashed) and band of each method the panel shows, in the colour of that
    method's curve that reaches furthest (the row compared over most of it), lighter, over the
    panel's x range and never past the paper's last point, success bands kept within [0, 1];
    returns how many it drew and the y values drawn."""
    end = max(float(c.steps[-1]) for c in mine)
    furthest: dict[tuple[str, str], tuple[float, str, Curve]] = {}
    for c, colour in zip(mine, colours, strict=True):
        match = paper_of(c).curve
        if match is not None:
            key = (match.panel, match.method)
            if key not in furthest or float(c.steps[-1]) > furthest[key][0]:
                furthest[key] = (float(c.steps[-1]), colour, c)
    ys: list[float] = []
    for _, colour, c in furthest.values():
        match = paper_of(c).curve
        assert match is not None
        x, mean, low, high = match.clipped(end)
        if c.metric == "success":
            low, high = np.clip(low, 0, 1), np.clip(high, 0, 1)
        if len(x):
            seeds = "seeds not stated" if match.variant else "5 seeds"
            ax.plot(x, mean, color=colour, ls="--", lw=1, alpha=0.7,
                    label=f"paper {match.method} ({match.source}, {seeds})")
            ax.fill_between(x, low, high, color=colour, alpha=0.1, lw=0)
            ys += [float(low.min()), float(high.max())]
    return len(furthest), ys


def _mark_off_scale(ax: Axes, levels: list[tuple[str, float]], percent: bool) -> None:
    """A level outside the zoomed y range is written at the edge it lies beyond."""
    low, high = ax.get_ylim()
    for name, value in levels:
        if value > high or value < low:
            text = f"{name} {value:.0%}" if percent else f"{name} {value:,.1f}"
            ax.annotate(f"{text} {'↑' if value > high else '↓'}", xy=(1.0, 1.0 if value > high else 0.0),
                        xycoords="axes fraction", ha="right", va="top" if value > high else "bottom",
                        fontsize=7, color="0.3")


def learning_curves_figure(curves: list[Curve], title_prefix: str = "", paper: bool = False,
                           windows: dict[str, list[tuple[float, float]]] | None = None) -> Figure:
    """Fig. 3/4 layout: one panel per task (or other key), mean ± 1 std (sample std) over seeds
    per curve, each curve its own colour and line style, the expert's level dashed and every
    other reference level a labelled dotted line. The y label names the curves' source
    (training episodes or eval.csv); a curve read from another source than its panel's says so
    in the legend. A curve counting another unit than the panel's x axis (BC's batches beside
    env steps) is drawn as a level, its final value, not as a curve. ``paper`` adds the paper's
    curve of each method shown (:func:`_draw_paper`); ``windows`` (per panel) shades the steps a
    report compared. The y range fits the curves and bands (a level beyond it is written at its
    edge), and the legend sits below each panel, whole: the figure is saved to fit it."""
    panels = list(dict.fromkeys(c.panel for c in curves))
    drawn = 0
    width = 4.2 * len(panels) if not paper else max(5.0 * len(panels), 6.4)
    fig, axes = plt.subplots(1, len(panels), figsize=(width, 3.4 if not paper else 4.2), squeeze=False)
    styles = iter(STYLES * (1 + len(curves) // len(STYLES)))
    for ax, panel in zip(axes[0], panels, strict=True):
        mine = [c for c in curves if c.panel == panel]
        main = next((c for c in mine if not c.fallback), mine[0])
        colours, ys, drawn_curves = [], [], []
        for c in mine:
            colour, style = next(styles)
            notes = [c.source_text] if c.fallback else []
            if c.unit != main.unit:  # another x unit: its final value, as a level
                final = float(c.values[:, -1].mean())
                label = (f"{c.label}: final after {step_label(float(c.steps[-1]))} "
                         f"{c.unit.replace('_', ' ')} (n={c.n_seeds}{''.join(f', {n}' for n in notes)})")
                ax.axhline(final, color=colour, ls=style, lw=1.5, label=label)
                ax.plot([1.0], [final], marker="D", color=colour, transform=ax.get_yaxis_transform(),
                        clip_on=False, label="_marker")
                ys.append(final)
                continue
            mean, std = c.values.mean(axis=0), seed_std(c.values)
            note = "".join(f", {n}" for n in notes)
            ax.plot(c.steps, mean, color=colour, ls=style, label=f"{c.label} (n={c.n_seeds}{note})")
            low, high = mean - std, mean + std
            if c.metric == "success":
                low, high = np.clip(low, 0, 1), np.clip(high, 0, 1)
            ax.fill_between(c.steps, low, high, color=colour, alpha=0.2)
            ys += [float(low.min()), float(high.max())]
            colours.append(colour)
            drawn_curves.append(c)
        if paper and drawn_curves:
            count, paper_ys = _draw_paper(ax, drawn_curves, colours)
            drawn += count
            ys += paper_ys
        for start, end in (windows or {}).get(panel, []):
            ax.axvspan(start, end, color="0.85", alpha=0.5, lw=0, zorder=0)
        if (windows or {}).get(panel):
            ax.axvspan(0, 0, color="0.85", alpha=0.5, lw=0, label="steps compared")
        span = (max(ys) - min(ys)) or 1.0
        ax.set_ylim(min(ys) - 0.08 * span, max(ys) + 0.08 * span)
        levels = list(dict.fromkeys((name, value) for c in mine for name, value in c.levels.items()))
        others = 0
        for name, value in levels:
            if name == EXPERT:
                ax.axhline(value, color="k", ls="--", lw=1, label=name)
            else:
                ax.axhline(value, color="0.35", ls=LEVEL_STYLES[others % len(LEVEL_STYLES)], lw=1.2,
                           label=name)
                others += 1
        ax.set_ylim(min(ys) - 0.08 * span, max(ys) + 0.08 * span)  # the levels do not widen it
        _mark_off_scale(ax, levels, main.metric == "success")
        what = "success rate" if main.metric == "success" else "return"
        ax.xaxis.set_major_formatter(FuncFormatter(step_label))
        ax.set(title=f"{title_prefix}{panel}", xlabel=main.unit.replace("_", " "),
               ylabel=f"{what} ({'training episodes' if main.source == 'train' else 'evaluation'})")
    sources = {c.source for c in curves}
    what = ("training episodes (last 100, stochastic)" if sources == {"train"}
            else "eval.csv (deterministic evaluations)" if sources == {"eval"}
            else "training episodes; eval.csv where marked")
    bands = "\npaper: its mean dashed, ± 1 std over its 5 seeds light (Fig. 3/4)" if drawn else ""
    fig.suptitle(f"mean ± 1 std over seeds; {what}{bands}", fontsize=9)
    fig.tight_layout()  # the panels first; the legends below them are fitted by the saved bbox
    for ax in axes[0]:
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1, frameon=False)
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
    fig.savefig(buf, format=fmt, dpi=120, bbox_inches="tight",  # the legends below the panels too
                metadata={"CreationDate": None} if fmt == "pdf" else None)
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
