"""Figures (matplotlib, imported when a figure is made, so that `import rotortrim` stays light)."""

from __future__ import annotations

import numpy as np

from .bands import band_scan
from .errors import InputError

#: Axis and legend labels of some quantities (by quantity name; others show their name).
LABELS = {
    "beta0": r"$\beta_0 - \beta_{0,d}$", "beta1c": r"$\beta_{1c} - \beta_{1c,d}$",
    "beta1s": r"$\beta_{1s} - \beta_{1s,d}$", "theta0": r"$\theta_0$", "theta_s": r"$\theta_s$",
    "theta_c": r"$\theta_c$", "CT_over_sigma_a": r"$C_T/\sigma a$ error",
}


def _plt():
    try:
        import matplotlib

        matplotlib.use("Agg", force=False) if not _interactive() else None
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover
        raise ImportError("plots need matplotlib: pip install 'rotortrim[plot]'") from exc
    return plt


def _interactive() -> bool:
    import matplotlib

    return matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps", "cairo")


def _deg(result, name: str, values: np.ndarray):
    """Angles in degrees, other quantities in their own unit (the result carries the model's)."""
    unit, angle = result.quantities.get(name, ("", False))
    return (np.degrees(values), "deg") if angle else (values, unit)


#: Line styles and markers of the overlaid runs: each differs from the main run's (solid, dots)
#: in style, width and marker, so that a run that coincides with another stays visible.
OVERLAY_STYLES = [("--", "x", 2.4), (":", "+", 2.0), ("-.", "^", 1.6), ((0, (1, 3)), "s", 1.4)]


def _units_label(result, names) -> str:
    """'(rad, rad/s)' for the units of ``names`` (angles in rad: the log panel is not in deg)."""
    units = sorted({result.quantities.get(nm, ("", False))[0] for nm in names} - {""})
    return f" ({', '.join(units)})" if units else ""


def _robust_limits(values: list[np.ndarray]):
    """y-limits that hold every run that stayed bounded (a diverging run's spike is clipped)."""
    finite = [v[np.isfinite(v)] for v in values if np.size(v)]
    finite = [v for v in finite if v.size]
    if not finite:
        return None
    lo = min(float(v.min()) for v in finite)
    hi = max(float(v.max()) for v in finite)
    pad = 0.08 * (hi - lo) if hi > lo else max(abs(hi), 1e-12) * 0.1
    return lo - pad, hi + pad


def plot_trim(result, path=None, *, overlay=None, labels=None, title=None):
    """Trim errors (top) and controls (middle) against period, the paper's Fig. 1 layout, with the
    convergence on a log scale below (max|g − d| and max|Δx| per period, the tolerance dashed).

    ``overlay`` is another TrimResult, or a list of them, drawn on the same axes in the styles
    of :data:`OVERLAY_STYLES` (e.g. the all-states-measured run beside the observer run, as in
    the paper's Fig. 2); ``labels`` names the main run and each overlay. The value axes hold
    the runs that stayed bounded; a diverging run is clipped and its last period marked."""
    plt = _plt()
    overlays = [] if overlay is None else (list(overlay) if isinstance(overlay, (list, tuple))
                                           else [overlay])
    labels = list(labels) if labels is not None else [""] * (1 + len(overlays))
    labels += [""] * (1 + len(overlays) - len(labels))
    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, figsize=(7.5, 8.5), sharex=True,
                                        constrained_layout=True,
                                        gridspec_kw={"height_ratios": [3, 3, 2]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    runs = [(result, ("-", "o", 1.2), labels[0])] + [
        (res, OVERLAY_STYLES[i % len(OVERLAY_STYLES)], labels[i + 1])
        for i, res in enumerate(overlays)]
    unit_e = unit_c = ""
    bounded_e, bounded_c = [], []
    proxies = []  # one legend entry per overlaid run (its style), beside the quantities' colours
    for res, (style, mark, width), lab in runs:
        k = np.arange(1, len(res.trim_errors) + 1)
        every = max(1, len(k) // 30)
        suffix = f" {lab}" if lab else ""
        main = res is result
        diverged = bool(res.extra.get("diverged_in_period")) and not res.converged
        alpha = 0.35 if diverged else 1.0  # a diverging run is drawn faint: it is clipped anyway
        hide = "" if main else "_"  # overlays' lines stay out of the legend (a proxy stands in)
        line = dict(linestyle=style, marker=mark, ms=3.5, markevery=every, lw=width, mfc="none",
                    alpha=alpha)
        bounded = bool(res.converged) or main
        for i, name in enumerate(res.constraint_names):
            v, unit_e = _deg(res, name, res.trim_errors[:, i])
            ax1.plot(k, v, color=colors[i % len(colors)],
                     label=f"{hide}{LABELS.get(name, name)}{suffix}", **line)
            if bounded:
                bounded_e.append(v)
        for i, name in enumerate(res.control_names):
            v, unit_c = _deg(res, name, res.control_history[:, i])
            ax2.plot(k, v, color=colors[i % len(colors)],
                     label=f"{hide}{LABELS.get(name, name)}{suffix}", **line)
            if bounded:
                bounded_c.append(v)
        if not main:
            proxies.append(plt.Line2D([], [], color="0.3", label=lab or "overlay",
                                      **dict(line, alpha=1.0, markevery=None)))
        if len(k):
            ax3.semilogy(k, np.max(np.abs(res.trim_errors), axis=1), linestyle=style,
                         color="C3", lw=width, alpha=alpha, label=f"max|g − d|{suffix}")
            ax3.semilogy(k, np.maximum(res.periodicity, 1e-300), linestyle=style, color="C7",
                         lw=width, alpha=alpha, label=f"max|Δx|{suffix}")
            if diverged:
                ax3.axvline(k[-1], color="0.3", lw=0.8, ls=style)
                ax3.annotate(f"diverged{suffix}", xy=(k[-1], ax3.get_ylim()[1]), fontsize=7,
                             ha="right", va="top", rotation=90)
    for ax, vals in ((ax1, bounded_e), (ax2, bounded_c)):
        lim = _robust_limits(vals)
        if lim is not None:
            ax.set_ylim(*lim)
    ax3.axhline(result.tol, color="0.4", lw=0.8, ls=":", label=f"tol {result.tol:g}")
    ax1.axhline(0, color="0.6", lw=0.8)
    ax1.set_ylabel(f"trim error{f' ({unit_e})' if unit_e else ''}")
    ax2.set_ylabel(f"control{f' ({unit_c})' if unit_c else ''}")
    ax3.set_ylabel("error" + _units_label(result, result.state_names + result.constraint_names))
    ax3.set_xlabel("period (revolution) n")
    main_label = labels[0] or "this run"
    for ax in (ax1, ax2):
        handles, names = ax.get_legend_handles_labels()
        if proxies:  # the quantities in the main run's style, then one entry per overlay
            names = [n.removesuffix(f" {labels[0]}") if labels[0] else n for n in names]
            handles += [plt.Line2D([], [], color="0.3", linestyle="-", marker="o", mfc="none",
                                   label=main_label)] + proxies
            names += [main_label] + [p.get_label() for p in proxies]
        ax.legend(handles, names, fontsize=7, ncol=2)
    ax3.legend(fontsize=7, ncol=2)
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3)
    status = "converged" if result.converged else "not converged"
    fig.suptitle(title or f"Trim of {result.model} ({result.method}, measured: {result.measure}, "
                          f"{status} in {result.iterations} periods)")
    if path is not None:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig


def _at_least_a_decade(ax, values) -> None:
    """Widen a log axis to whole decades, so that it shows at least two labelled ticks."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v) & (v > 0)]
    if v.size:
        lo, hi = np.floor(np.log10(v.min())), np.ceil(np.log10(v.max()))
        if hi - lo < 1:
            hi = lo + 1
        ax.set_ylim(10.0 ** lo, 10.0 ** hi)


#: Display names of states and controls in the stabilization plots.
NAMES = {"roll": "roll", "pitch": "pitch", "roll_moment": "roll moment M"}


def _unit(result, name: str) -> str:
    return result.quantities.get(name, ("", False))[0]


def _time_label(unit) -> str:
    if unit == "s":
        return "time (s)"
    if unit:
        return f"time ({unit})"
    return "time"


def plot_stabilize(result, path=None, *, outputs=("roll", "pitch"), overlay=None, title=None):
    """The paper's Figs. 3 and 4: each output (e.g. roll and pitch, in degrees) against time,
    the control below it as a staircase (held over each period, changed once per period), and
    the periodicity error max|Δx| per period on a log scale at the bottom.

    ``overlay`` (e.g. the free response) is drawn dashed on the output panels. The control
    panel is left out of a run without control (Fig. 4). Times are in the model's unit
    (seconds for ground-resonance, with the revolutions on the top axis)."""
    plt = _plt()
    from matplotlib.ticker import ScalarFormatter

    outputs = [o for o in outputs if o in result.state_names] or result.state_names[:2]
    show_u = bool(result.control) and result.control_history.size > 0
    heights = [1.0] * len(outputs) + ([0.8] if show_u else []) + [0.7]
    fig, axes = plt.subplots(len(heights), 1, figsize=(8.0, 1.9 * sum(heights) + 1.2),
                             sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": heights})
    tau = result.interval or (result.t[-1] / max(len(result.periodicity), 1))
    n_per = len(result.periodicity)
    edges = tau * np.arange(n_per + 1)
    colors = {"roll": "tab:blue", "pitch": "tab:orange"}
    for ax, name in zip(axes, outputs):
        v, unit = _deg(result, name, result.state(name))
        c = colors.get(name, None)
        if overlay is not None:
            ov, _ = _deg(overlay, name, overlay.state(name))
            ax.plot(overlay.t, ov, "--", lw=0.8, color="0.55", label="no control")
        ax.plot(result.t, v, lw=1.0, color=c, label="controlled" if overlay is not None else None)
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_ylabel(f"{NAMES.get(name, name)}" + (f" ({unit})" if unit else ""))
        if overlay is not None:
            ax.legend(fontsize=8, loc="upper right")
    row = len(outputs)
    if show_u:
        ax = axes[row]
        row += 1
        single = len(result.control_names) == 1
        for i, name in enumerate(result.control_names):
            vals = result.control_history[:, i]
            c = "tab:green" if single else f"C{i}"
            ax.stairs(vals, edges, baseline=None, lw=1.4, color=c, label=NAMES.get(name, name))
            if single:
                v = vals[-1]
                final = (f"{v:,.0f}" if abs(v) >= 100 else f"{v:.4g}").replace("-", "\u2212")
                ax.annotate(f"final {final} {_unit(result, name)}".rstrip(),
                            xy=(edges[-1], v), xytext=(-4, 6), textcoords="offset points",
                            ha="right", fontsize=8, color=c)
        if not single:
            ax.legend(fontsize=8, ncol=len(result.control_names), loc="best")
        ax.axhline(0.0, color="0.4", lw=0.6)
        unit = {_unit(result, nm) for nm in result.control_names} - {""}
        label = ", ".join(NAMES.get(nm, nm) for nm in result.control_names)
        ax.set_ylabel(label + (f" ({unit.pop()})" if len(unit) == 1 else ""))
        fmt = ScalarFormatter(useMathText=True)
        fmt.set_powerlimits((-3, 4))
        ax.yaxis.set_major_formatter(fmt)
    ax = axes[row]
    per = np.asarray(result.periodicity)
    ax.semilogy(edges[1:], np.where(per > 0, per, np.nan), ".-", ms=3, lw=0.8, color="tab:red")
    from matplotlib.ticker import NullFormatter

    ax.yaxis.set_minor_formatter(NullFormatter())
    _at_least_a_decade(ax, per)
    if result.tol and result.control:
        ax.axhline(result.tol, color="0.3", ls=":", lw=1.0)
        ax.annotate(f"tol {result.tol:g}", xy=(edges[0], result.tol), xytext=(2, 3),
                    textcoords="offset points", fontsize=8, color="0.3")
    settled = result.periods_to(result.tol) if result.tol else None
    if settled is not None and result.control:
        ax.axvline(edges[settled], color="tab:red", lw=0.6, alpha=0.6)
        for a in axes[:-1]:
            a.axvline(edges[settled], color="tab:red", lw=0.6, alpha=0.4)
        ax.annotate(f"settled: period {settled}", xy=(edges[settled], per.max()),
                    xytext=(4, -10), textcoords="offset points", fontsize=8, color="tab:red")
    ax.set_ylabel(r"max$|\Delta x|$ per period" + _units_label(result, result.state_names))
    ax.set_xlabel(_time_label(result.time_unit))
    ax.set_xlim(0.0, edges[-1])
    for a in axes:
        a.grid(alpha=0.3)
    if result.time_unit == "s" and result.parameters.get("Omega"):
        rev = 2 * np.pi / result.parameters["Omega"]
        top = axes[0].secondary_xaxis("top", functions=(lambda t: t / rev, lambda r: r * rev))
        top.set_xlabel("revolutions", fontsize=9)
    if result.control:
        measured = "all states" if result.measure == "all" else \
            ", ".join(result.measure.split(",")) + " (observer)"
        head = title or f"{result.model}: controlled, measured: {measured}"
        status = (f"settled: max|Δx| < {result.tol:g} from period {settled}" if settled else
                  f"not settled: max|Δx| = {per[-1]:.2e} in period {n_per}")
    else:
        head = title or f"{result.model}: no control"
        status = f"max|Δx| per period ×{per[-1] / per[0]:.3g} over {n_per} periods" if \
            per.size and per[0] > 0 else ""
    sub = [f"open loop ρ(A) = {result.spectral_radius_open:.4f}"] if \
        result.spectral_radius_open is not None else []
    if result.spectral_radius_closed is not None:
        sub.append(f"ρ(A−BG) = {result.spectral_radius_closed:.4f}")
    if result.spectral_radius_observer is not None:
        sub.append(f"ρ(A−LCA) = {result.spectral_radius_observer:.4f}")
    fig.suptitle(head + "\n" + "; ".join(filter(None, [status, ", ".join(sub)])), fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig


def _boundary(y: str):
    """The stability boundary of a sweep column: |Λ| = 1 for multipliers, zero damping."""
    if y == "max_multiplier" or y.startswith("multiplier_") or y.endswith("_radius"):
        return 1.0, r"$|\Lambda| = 1$ (unit circle)"
    if y.startswith("damping_"):
        return 0.0, r"zero damping ($|\Lambda| = 1$)"
    return None, None


def plot_sweep(result, path=None, *, y: str = "max_multiplier", x: str | None = None,
               title: str | None = None):
    """A stability map of a sweep: ``y`` against one swept parameter (a line, the unstable
    intervals shaded) or a heat map over two (the boundary drawn as a contour), with the
    unit-circle boundary |Λ| = 1 (or zero damping) marked and failed cases crossed."""
    plt = _plt()
    swept = list(result.swept)
    if x is not None:
        if x not in swept:
            raise InputError(f"--x {x!r} is not a swept parameter; swept: {', '.join(swept)}")
        swept.remove(x)
        swept.insert(0, x)
    if not 1 <= len(swept) <= 2:
        raise InputError(f"plot-sweep draws one or two swept parameters; this sweep has "
                         f"{len(swept)}{': ' + ', '.join(swept) if swept else ''}")
    v = result.column(y)
    err = np.array([bool(r.get("error")) for r in result.rows])
    level, level_label = _boundary(y)
    fig, ax = plt.subplots(figsize=(7.5, 4.8), constrained_layout=True)
    if len(swept) == 1:
        p = swept[0]
        xs = result.column(p)
        order = np.argsort(xs, kind="stable")
        xs, v, err = xs[order], v[order], err[order]
        ax.plot(xs, v, "o-", ms=3.5, label=y)
        if level is not None:
            ax.axhline(level, color="k", ls="--", lw=1, label=level_label)
            sign = 1.0 if level == 1.0 else -1.0  # unstable: |Λ| above 1, damping below 0
            for k, (lo, hi) in enumerate(band_scan(xs, sign * v, sign * level)):
                ax.axvspan(xs[0] if lo is None else lo, xs[-1] if hi is None else hi,
                           color="tab:red", alpha=0.15, lw=0, label="unstable" if k == 0 else None)
        if err.any():
            base = np.nanmin(v) if np.isfinite(v).any() else 0.0
            ax.plot(xs[err], np.full(err.sum(), base), "x", color="tab:red", ms=7,
                    label="failed case")
        ax.set_xlabel(p)
        ax.set_ylabel(y)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    else:
        p, q = swept
        xs, ys = result.column(p), result.column(q)
        ux, uy = np.unique(xs), np.unique(ys)
        Z = np.full((len(uy), len(ux)), np.nan)
        for xi, yi, vi in zip(xs, ys, v):
            Z[np.searchsorted(uy, yi), np.searchsorted(ux, xi)] = vi
        norm = None
        if level is not None and np.isfinite(Z).any() and np.nanmin(Z) < level < np.nanmax(Z):
            from matplotlib.colors import TwoSlopeNorm

            norm = TwoSlopeNorm(vcenter=level, vmin=np.nanmin(Z), vmax=np.nanmax(Z))
        cmap = ("RdBu_r" if level == 1.0 else "RdBu") if norm is not None else "viridis"
        mesh = ax.pcolormesh(ux, uy, Z, shading="nearest", cmap=cmap, norm=norm)
        fig.colorbar(mesh, ax=ax, label=y)
        if level is not None and len(ux) > 1 and len(uy) > 1 and np.isfinite(Z).any() \
                and np.nanmin(Z) < level < np.nanmax(Z):
            cs = ax.contour(ux, uy, Z, levels=[level], colors="k", linewidths=1.6)
            ax.clabel(cs, fmt={level: "|Λ| = 1" if level == 1.0 else "damping 0"},
                      fontsize=8)
        if err.any():
            ax.plot(xs[err], ys[err], "x", color="tab:red", ms=7, label="failed case")
            ax.legend(fontsize=8)
        ax.set_xlabel(p)
        ax.set_ylabel(q)
    fig.suptitle(title or f"{y} over {' × '.join(swept)}"
                 + (f" ({level_label} marked)" if level is not None else ""), fontsize=10)
    if path is not None:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig

