"""Plots of spectral optical properties (matplotlib, headless)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from scatterlab.bssrdf.models import MODEL_LABELS
from scatterlab.files import write_atomically
from scatterlab.optics import SpectralOptics


def pyplot():
    """matplotlib.pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | os.PathLike, *, dpi: int = 120, overwrite: bool = False) -> Path:
    """Save ``fig`` atomically (never clobbering unasked) and close it."""
    try:
        return write_atomically(path, lambda tmp: fig.savefig(tmp, dpi=dpi), overwrite=overwrite)
    finally:
        pyplot().close(fig)


def plot_spectral_optics(
    curves: Sequence[SpectralOptics],
    labels: Sequence[str],
    path: str | os.PathLike,
    *,
    title: str = "",
    overwrite: bool = False,
) -> Path:
    """Save σs(λ), σa(λ) (log scale, mm⁻¹) and g(λ) panels, one line per curve, to ``path``."""
    fig, axes = pyplot().subplots(1, 3, figsize=(13, 4.6), constrained_layout=True)
    panels = [
        ("sigma_s_per_m", "scattering σs [mm⁻¹]", True),
        ("sigma_a_per_m", "absorption σa [mm⁻¹]", True),
        ("g", "asymmetry g", False),
    ]
    for curve, label in zip(curves, labels):
        for ax, (attr, _, is_coefficient) in zip(axes, panels):
            values = getattr(curve, attr) * (1e-3 if is_coefficient else 1.0)
            ax.plot(curve.wavelength_nm, values, marker="o", markersize=3, label=label)
    for ax, (_, ylabel, log) in zip(axes, panels):
        ax.set_xlabel("wavelength [nm]")
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if log:
            ax.set_yscale("log", nonpositive="mask")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncols=min(len(names), 4), fontsize=8)
    if title:
        fig.suptitle(title)
    return save_figure(fig, path, overwrite=overwrite)


def plot_bssrdf_profiles(models: dict, reference, path: str | os.PathLike, *, title: str = "",
                         overwrite: bool = False) -> Path:
    """Exitance profiles in the plane of incidence (log scale), reference with 2σ error bars."""
    fig, ax = pyplot().subplots(figsize=(7, 4.5), constrained_layout=True)
    for name, profile in models.items():
        ax.plot(profile.x_m * 1e3, profile.exitance, label=MODEL_LABELS.get(name, name))
    if reference is not None:
        ok = reference.exitance > 0
        ax.errorbar(reference.x_m[ok] * 1e3, reference.exitance[ok], yerr=2 * reference.error[ok], fmt="o", ms=3,
                    color="k", capsize=2, label="Monte Carlo reference (±2σ)")
    ax.set_yscale("log")
    ax.set_xlabel("position in the plane of incidence [mm] (light from the left)")
    ax.set_ylabel("exitance per transmitted power [m⁻²]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title, fontsize=10)
    return save_figure(fig, path, overwrite=overwrite)
