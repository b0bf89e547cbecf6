"""Plots of front radius against time: measured (two cameras, their spread as a band) against
a model's fronts. Each function returns a :class:`matplotlib.figure.Figure` (no pyplot state,
no backend chosen here); the caller saves it (``fig.savefig(path)``)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

COLOURS = {"fluid": "tab:blue", "grain": "tab:brown"}


def _figure(size=(8.0, 4.5)):
    from matplotlib.figure import Figure

    return Figure(figsize=size, dpi=100)


def front_figure(title: str, records: dict, model: dict, delay: float = 0.0,
                 origin: float | None = None):
    """Front radius against time of one run.

    ``records``: phase → :class:`graflow.comparison.fronts.FrontRecord` (measured; missing
    phases skipped); ``model``: phase → ``(t, r)`` of the model's front (NaN where it
    vanished), drawn at t + ``delay`` (the model's release after the record's origin);
    ``origin``: the column radius r0, drawn as a dotted line. Measured: the mean of the
    cameras, the band between them, each camera as dots; times where the model's front has
    vanished are marked with crosses at the bottom of the axes."""
    fig = _figure()
    ax = fig.add_subplot()
    markers = ("o", "s")
    for phase, rec in records.items():
        if rec is None or rec.empty:
            continue
        c = COLOURS.get(phase, "k")
        v, s = rec.value, rec.spread
        ax.fill_between(rec.time, v - np.nan_to_num(s), v + np.nan_to_num(s), color=c,
                        alpha=0.25, lw=0, label=f"{phase} front: camera spread")
        ax.plot(rec.time, v, color=c, lw=1.2, label=f"{phase} front: measured (camera mean)")
        for k, cam in enumerate(rec.cameras):
            if np.isfinite(cam).any():
                ax.plot(rec.time, cam, ls="none", marker=markers[k % 2], ms=2.0, mfc="none",
                        color=c, alpha=0.6, label=f"{phase} front: camera {k + 1}")
    for phase, (t, r) in model.items():
        if t is None or r is None:
            continue
        c = COLOURS.get(phase, "k")
        t = np.asarray(t, float) + delay
        r = np.asarray(r, float)
        ax.plot(t, r, color=c, lw=1.6, ls="--", label=f"{phase} front: model")
        gone = ~np.isfinite(r)
        if gone.any():
            ax.plot(t[gone], np.zeros(gone.sum()), ls="none", marker="x", color=c, ms=4,
                    transform=ax.get_xaxis_transform(), clip_on=False,
                    label=f"{phase} front: vanished in the model")
    if origin is not None:
        ax.axhline(origin, color="0.5", lw=0.8, ls=":", label="column radius r0")
    ax.set_xlabel("time after frame 0 [s]" + (f" (model released at {delay:g} s)"
                                               if delay else ""))
    ax.set_ylabel("front radius r [m]")
    ax.set_title(title, fontsize="medium")
    ax.legend(fontsize="x-small", ncol=2, loc="lower right")
    fig.tight_layout()
    return fig


def summary_figure(labels: Sequence[str], values: dict[str, Sequence[float | None]],
                   tolerance: float | None = None):
    """Relative RMS error (RMS / the front's travel) of each run, one bar per phase;
    ``values``: phase → one value per label (None: no such front)."""
    fig = _figure((max(6.0, 1.2 * len(labels) + 2.0), 4.5))
    ax = fig.add_subplot()
    x = np.arange(len(labels))
    width = 0.8 / max(len(values), 1)
    for k, (phase, vals) in enumerate(values.items()):
        y = np.array([np.nan if v is None else v for v in vals], float)
        ax.bar(x + (k - (len(values) - 1) / 2) * width, y, width,
               color=COLOURS.get(phase, None), label=f"{phase} front")
    if tolerance is not None:
        ax.axhline(tolerance, color="k", lw=0.8, ls="--", label=f"accepted ({tolerance:g})")
    ax.set_xticks(x, labels, rotation=30, ha="right", fontsize="x-small")
    ax.set_ylabel("RMS error / front travel")
    ax.set_title("front errors over the whole record", fontsize="medium")
    ax.legend(fontsize="small")
    fig.tight_layout()
    return fig


def delay_figure(delays: Sequence[float], early: dict[str, Sequence[float | None]],
                 whole: dict[str, Sequence[float | None]], run: str):
    """RMS error against the model's release delay: over the early record and the whole."""
    fig = _figure((6.0, 4.0))
    ax = fig.add_subplot()
    for phase in whole:
        c = COLOURS.get(phase, "k")
        f = lambda v: np.array([np.nan if e is None else e for e in v], float)
        ax.plot(delays, f(whole[phase]), color=c, marker="o", label=f"{phase}: whole record")
        if phase in early:
            ax.plot(delays, f(early[phase]), color=c, marker="s", ls="--",
                    label=f"{phase}: early record")
    ax.set_xlabel("release delay of the model [s]")
    ax.set_ylabel("RMS error [m]")
    ax.set_title(f"{run}: release delay", fontsize="small")
    ax.legend(fontsize="x-small")
    fig.tight_layout()
    return fig
