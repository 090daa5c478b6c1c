"""PNG figures written by the project: learning curves, reward shape, distance histograms, paired scatter."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from invman.runtime.atomic import write_bytes_via


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def method_of(run: str) -> str:
    """The method a run folder belongs to: ``LABEL-seedK`` -> ``LABEL`` (other names stay as they are)."""
    head, sep, seed = run.rpartition("-seed")
    return head if sep and seed.isdigit() else run


def _seed_band(curves: Sequence[Sequence[Mapping[str, float]]], key: str) -> tuple[list[int], Any, Any, Any]:
    """Steps every run reached, and the mean, min and max of ``key`` (in %) across the runs there."""
    by_step = [{int(c["steps"]): 100 * c[key] for c in curve if c.get(key) is not None} for curve in curves]
    steps = sorted(set.intersection(*(set(run) for run in by_step)))
    values = np.array([[run[s] for s in steps] for run in by_step], dtype=float)
    return steps, values.mean(axis=0), values.min(axis=0), values.max(axis=0)


def learning_curve_png(curves: Mapping[str, Sequence[Mapping[str, float]]], path: str | Path) -> Path:
    """Success rate against env steps, one colour per method (runs ``LABEL-seedK`` grouped): the mean over
    training seeds with their min-max band, periodic evaluation on fixed episodes (solid) and the last
    50 training episodes, which the policy's exploration noise acts in (dotted)."""
    plt = _pyplot()
    methods: dict[str, list[Sequence[Mapping[str, float]]]] = {}
    for run, curve in curves.items():
        if curve:
            methods.setdefault(method_of(run), []).append(curve)
    fig, ax = plt.subplots(figsize=(6 + 2.5 * (len(methods) > 4), 3.6), dpi=120)
    for method, runs in methods.items():
        steps, mean, low, high = _seed_band(runs, "success")
        label = f"{method} ({len(runs)} seeds)" if len(runs) > 1 else method
        (line,) = ax.plot(steps, mean, marker="o", ms=3, label=label)
        if len(runs) > 1:
            ax.fill_between(steps, low, high, color=line.get_color(), alpha=0.15, lw=0)
        if any(c.get("train_success") is not None for curve in runs for c in curve):
            train_steps, train_mean, _, _ = _seed_band(runs, "train_success")
            ax.plot(train_steps, train_mean, ls=":", color=line.get_color())
    ax.plot([], [], ls=":", color="black", label="dotted: training episodes")
    ax.axhline(98, color="grey", ls="--", lw=0.8)
    ax.set_xlabel("env steps")
    ax.set_ylabel("success @ 1 cm (%)")
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    if len(methods) > 4:  # many methods: the legend beside the axes, not over the curves
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    else:
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written


def reward_shape_png(scale: float, path: str | Path) -> Path:
    """Paper Fig. 2: the active term tanh(m/c) and the one-sided fence term min(0, tanh(m/c))."""
    plt = _pyplot()
    margin = np.linspace(-4 * scale, 4 * scale, 400)
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    ax.plot(margin * 1000, np.tanh(margin / scale), label="active: tanh(m / c)")
    ax.plot(margin * 1000, np.minimum(0, np.tanh(margin / scale)), label="fence: min(0, tanh(m / c))", ls="--")
    ax.plot(margin * 1000, np.tanh(margin / scale) * 0 + margin / scale, label="unbounded: m / c", ls=":", alpha=0.6)
    ax.set_ylim(-1.5, 1.5)
    ax.axvline(0, color="grey", lw=0.6)
    ax.set_xlabel(f"margin m (mm), c = {scale * 1000:.0f} mm")
    ax.set_ylabel("reward term")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written


def distance_shares(values: Sequence[float] | np.ndarray, bins: Any) -> Any:
    """Per cent of ``values`` in each bin, those outside the bins counted in the first or last."""
    return 100 * np.histogram(np.clip(values, bins[0], bins[-1]), bins=bins)[0] / len(values)


def distance_histogram_png(distances: Mapping[str, Sequence[float]], path: str | Path) -> Path:
    """Final distance to src, one panel per method (share of its episodes, log-spaced bins from 0.1 mm
    to 1 m so that sub-millimetre restores and cubes knocked away both show; the ends collect the rest)."""
    return _shares_png(
        distances,
        path,
        np.logspace(-1, 3, 41),
        what="final distances",
        unit="mm",
        xlabel="final distance to src (mm, log; dashed: 10 mm = success)",
        color="tab:blue",
        log=True,
        success_at=10,
    )


def yaw_error_histogram_png(errors: Mapping[str, Sequence[float]], path: str | Path) -> Path:
    """The turn about z left at the end (degrees, folded into the shape's symmetry), one panel per method:
    share of its episodes in 1-degree bins up to 45 (a cube's farthest)."""
    return _shares_png(
        errors,
        path,
        np.linspace(0.0, 45.0, 46),
        what="orientation errors",
        unit="deg",
        xlabel="turn about z left at the end (degrees, folded into the cube's quarter turn)",
        color="tab:orange",
    )


def _shares_png(
    values_by_method: Mapping[str, Sequence[float]],
    path: str | Path,
    bins: Any,
    what: str,
    unit: str,
    xlabel: str,
    color: str,
    log: bool = False,
    success_at: float | None = None,
) -> Path:
    """One panel per method: the share of its episodes in each bin, on a log axis where ``log``, a dashed
    line at ``success_at`` where given."""
    plt = _pyplot()
    methods = [(label, np.asarray(values, dtype=float)) for label, values in values_by_method.items() if len(values)]
    if not methods:
        raise ValueError(f"no {what} to plot: every method's list is empty ({sorted(values_by_method)})")
    shares = [distance_shares(v, bins) for _, v in methods]
    top = 10 * np.ceil(max(s.max() for s in shares) / 10)
    fig, axes = plt.subplots(
        len(methods), 1, figsize=(6, 0.9 + 0.75 * len(methods)), dpi=120, sharex=True, squeeze=False
    )
    for ax, (label, values), share in zip(axes[:, 0], methods, shares, strict=True):
        ax.stairs(share, bins, fill=True, color=color)
        if success_at is not None:
            ax.axvline(success_at, color="grey", ls="--", lw=0.8)
        if log:
            ax.set_xscale("log")
        ax.set_ylim(0, top)
        ax.set_yticks([0, top])
        ax.tick_params(labelsize=7)
        ax.text(
            1.01,
            0.5,
            f"{label}\nn={len(values)}, median {np.median(values):.3g} {unit}",
            transform=ax.transAxes,
            fontsize=7,
            va="center",
        )
    axes[len(methods) // 2, 0].set_ylabel("% of episodes", fontsize=8)
    axes[-1, 0].set_xlabel(xlabel, fontsize=8)
    fig.tight_layout()
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written


def paired_scatter_png(base: Sequence[float] | np.ndarray, learned: Mapping[str, Any], path: str | Path) -> Path:
    """Per episode, the base controller's final distance (x) against each learned policy's (y) on the same
    seed, log axes; below the diagonal the learned policy ended closer."""
    plt = _pyplot()
    x = np.maximum(np.asarray(base, dtype=float), 0.01)
    fig, ax = plt.subplots(figsize=(4.8, 4.4), dpi=120)
    for label, values in learned.items():
        y = np.maximum(np.asarray(values, dtype=float), 0.01)
        if len(y) != len(x):
            raise ValueError(f"{label}: {len(y)} episodes, the base has {len(x)}; pair the same seeds")
        below = float(np.mean(y < x))
        ax.scatter(x, y, s=9, alpha=0.6, label=f"{label} (closer on {100 * below:.0f} %)")
    low = min(0.01, float(x.min()))
    high = max(float(x.max()), *(float(np.max(v)) for v in learned.values()), 10.0)
    ax.plot([low, high], [low, high], color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("base controller alone: final distance (mm)")
    ax.set_ylabel("learned policy: final distance (mm)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written


# one object's distance line each; typed here, since left to inference a fresh install's mypy joined
# the mixed literals differently in the two loops below
_LineStyle = str | tuple[int, tuple[int, ...]]
_OBJECT_STYLES: tuple[_LineStyle, ...] = (":", "-.", (0, (1, 3)), (0, (5, 2, 1, 2, 1, 2)))


def _objects(curve: Sequence[Mapping[str, Any]]) -> list[str]:
    """The restored objects a curve measures one by one (a several-object task's; none for one object)."""
    return sorted({obj for point in curve for obj in point.get("by_object", {})})


def seed_curves_png(
    curves: Mapping[str, Sequence[Mapping[str, Any]]], path: str | Path, chosen: Mapping[str, int] | None = None
) -> Path:
    """One method's runs, seed by seed: periodic success and mean distance against env steps, the
    floor (each run's step-0 point, the policy holding still: the prefix's own share of those
    episodes) dashed, and a star at ``chosen[run]``, the steps of the evaluation whose policy the run
    yields. Where several objects are restored, each one's own mean distance is a thinner line beside
    the worst one's (``distance_mm``)."""
    plt = _pyplot()
    fig, (success_ax, distance_ax) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=120)
    for run, curve in curves.items():
        steps = [int(c["steps"]) for c in curve]
        (line,) = success_ax.plot(steps, [100 * c["success"] for c in curve], marker="o", ms=2, label=run)
        distance_ax.plot(steps, [c["distance_mm"] for c in curve], marker="o", ms=2, color=line.get_color())
        for obj, dashes in zip(_objects(curve), _OBJECT_STYLES, strict=False):  # several objects: each one's
            each = [c.get("by_object", {}).get(obj, {}).get("distance_mm", np.nan) for c in curve]
            distance_ax.plot(steps, each, ls=dashes, lw=0.9, color=line.get_color())
        if curve:
            success_ax.axhline(100 * curve[0]["success"], color=line.get_color(), ls="--", lw=0.8)
            distance_ax.axhline(curve[0]["distance_mm"], color=line.get_color(), ls="--", lw=0.8)
        best = [c for c in curve if chosen and int(c["steps"]) == chosen.get(run)]
        for point in best[-1:]:
            style = {"marker": "*", "ms": 11, "color": line.get_color(), "mec": "black", "mew": 0.5, "zorder": 5}
            success_ax.plot([point["steps"]], [100 * point["success"]], **style)
            distance_ax.plot([point["steps"]], [point["distance_mm"]], **style)
    success_ax.plot([], [], ls="--", color="black", lw=0.8, label="dashed: holding still (step 0)")
    objects = sorted({obj for curve in curves.values() for obj in _objects(curve)})
    for obj, key_dashes in zip(objects, _OBJECT_STYLES, strict=False):
        success_ax.plot([], [], ls=key_dashes, color="black", lw=0.9, label=f"{obj}'s own distance")
    if chosen:
        success_ax.plot([], [], marker="*", ls="", color="black", label="star: the policy the run yields")
    success_ax.set(xlabel="env steps", ylabel="success @ 1 cm (%)", ylim=(-2, 102))
    distance_ax.set(xlabel="env steps", ylabel="mean final distance (mm)", yscale="log")
    # below the axes: a run that collapses late crosses every corner of the success panel
    fig.legend(*success_ax.get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=7, frameon=False)
    for ax in (success_ax, distance_ax):
        ax.grid(alpha=0.3)
        ax.xaxis.set_major_formatter(lambda steps, _: f"{steps / 1000:g}k" if steps else "0")
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written


def success_by_perturbation_png(
    episodes: Mapping[str, tuple[Sequence[float], Sequence[bool]]], path: str | Path, bin_mm: float = 5.0
) -> Path:
    """Success @ 1 cm against how far the perturbation moved the object (mm), one line per method, each
    point a bin of ``bin_mm`` with its episode count."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3.6), dpi=120)
    for label, (moved, success) in episodes.items():
        moved_mm, won = np.asarray(moved, dtype=float), np.asarray(success, dtype=bool)
        bins = np.arange(0.0, moved_mm.max() + bin_mm, bin_mm)
        which = np.clip(np.digitize(moved_mm, bins) - 1, 0, len(bins) - 1)
        centres, rates, counts = [], [], []
        for index in range(len(bins)):
            inside = which == index
            if inside.any():
                centres.append(bins[index] + bin_mm / 2)
                rates.append(100 * won[inside].mean())
                counts.append(int(inside.sum()))
        (line,) = ax.plot(centres, rates, marker="o", label=label)
        for x, y, n in zip(centres, rates, counts, strict=True):
            ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(0, 4), fontsize=6, color=line.get_color())
    ax.axvline(10, color="grey", ls="--", lw=0.8)
    ax.set(xlabel="perturbation: how far the object was moved (mm; dashed: 10 mm)", ylabel="success @ 1 cm (%)")
    ax.set_ylim(-2, 108)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    written = write_bytes_via(path, lambda tmp: fig.savefig(tmp, format="png"))
    plt.close(fig)
    return written
