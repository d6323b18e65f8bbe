"""Modal-analysis report: frequencies, effective modal mass per direction, mode-shape plots.

Command line: ``python -m suspension_sim.fe.modal_report --help``. With ``--compare``
the frequencies of a second model (e.g. the rigid-link corner) are tabled next to
the first, mode by mode.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from suspension_common.tool import tool_main
from .loader import load_fe_model
from .modal import ModalResult, modal_analysis
from .model import FrameModel


def plot_mode_shapes(model: FrameModel, result: ModalResult, path: str | Path, n: int | None = None) -> Path:
    """Plot the first ``n`` (default all) mode shapes over the undeformed frame into ``path``."""
    import matplotlib  # matplotlib (~0.4 s) only when figures are drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # after choosing the Agg backend

    n = min(n or len(result.frequencies_hz), len(result.frequencies_hz))
    cols = min(n, 3)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.4 * rows), squeeze=False)
    xy = model.xy_m
    size = max(float(np.ptp(xy[:, 0])), float(np.ptp(xy[:, 1])), 1e-3)
    for k, ax in enumerate(axes.flat):
        if k >= n:
            ax.axis("off")
            continue
        phi = result.shapes[:, k].reshape(-1, 3)[:, :2]
        amp = np.max(np.abs(phi))
        d = xy + (0.15 * size / amp if amp > 0 else 0.0) * phi
        for e in model.elements:
            ax.plot(xy[[e.i, e.j], 0], xy[[e.i, e.j], 1], color="0.75", lw=1)
            ax.plot(d[[e.i, e.j], 0], d[[e.i, e.j], 1], color="C0", lw=2)
        for s in model.springs:
            if s.j is not None:
                ax.plot(d[[s.i, s.j], 0], d[[s.i, s.j], 1], color="C1", ls="--", lw=1)
        ax.plot(d[:, 0], d[:, 1], "k.", ms=3)
        ax.set_title(f"mode {k + 1}: {result.frequencies_hz[k]:.3g} Hz")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(f"{model.name}: mode shapes (undeformed grey, springs dashed)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def _pct(x: float) -> str:
    return "n/a" if np.isnan(x) else f"{x:.2f}"


def modal_table(result: ModalResult) -> list[str]:
    """Markdown table lines: frequency and effective mass fractions (u, v, cumulative v) per mode."""
    fu, fv = (100 * result.effective_mass_fraction(d) for d in ("u", "v"))
    lines = ["| mode | f [Hz] | eff. mass u [%] | eff. mass v [%] | cumulative v [%] |", "|---|---|---|---|---|"]
    lines += [f"| {k + 1} | {f:.4g} | {_pct(a)} | {_pct(b)} | {_pct(c)} |"
              for k, (f, a, b, c) in enumerate(zip(result.frequencies_hz, fu, fv, np.cumsum(fv)))]
    return lines


def write_modal_report(model_name: str, out_dir: str | Path, n_modes: int = 6, compare: str | None = None) -> Path:
    """Write ``<model>_modal.md`` (and the mode-shape PNG) into ``out_dir``; ``compare`` adds a second model."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    model = load_fe_model(model_name)
    result = modal_analysis(model, min(n_modes, len(model.free_dofs)))
    lines = [f"# Modal analysis: {model.name}", "",
             f"Total mass: {model.total_mass_kg('v'):.4g} kg; free DOFs: {len(model.free_dofs)}. "
             "Effective modal mass per direction as a share of the mass moving with a unit rigid "
             "translation of all free DOFs.", ""] + modal_table(result)
    png = plot_mode_shapes(model, result, out / f"{model.name}_modes.png")
    lines += ["", f"![mode shapes]({png.name})", ""]
    if compare:
        other = load_fe_model(compare)
        res2 = modal_analysis(other, min(n_modes, len(other.free_dofs)))
        m = min(len(result.frequencies_hz), len(res2.frequencies_hz))
        lines += [f"## Comparison with {other.name}", "",
                  f"| mode | {model.name} [Hz] | {other.name} [Hz] | difference [%] |", "|---|---|---|---|"]
        lines += [f"| {k + 1} | {a:.4g} | {b:.4g} | {100 * (b - a) / a:+.2f} |"
                  for k, (a, b) in enumerate(zip(result.frequencies_hz[:m], res2.frequencies_hz[:m]))]
        lines += ["", f"### {other.name}", ""] + modal_table(res2)
    path = out / f"{model.name}_modal.md"
    path.write_text("\n".join(lines) + "\n")
    return path


@tool_main("suspension_fe_modal")
def main(argv: Sequence[str] | None = None) -> int:
    """Console script ``suspension_fe_modal``: the modal report of an FE model."""
    ap = argparse.ArgumentParser(
        prog="suspension_fe_modal",
        description="Natural frequencies, effective modal masses and mode-shape plots of an FE model.")
    ap.add_argument("model", help="model name in config/fe/ (e.g. wishbone_flexible) or a path to its YAML")
    ap.add_argument("--modes", type=int, default=6, help="number of modes (default: %(default)s)")
    ap.add_argument("--compare", help="a second model whose frequencies are tabled alongside (e.g. wishbone_rigid)")
    ap.add_argument("--out", default="modal_report", help="output folder (default: %(default)s)")
    args = ap.parse_args(argv)
    print(write_modal_report(args.model, args.out, args.modes, args.compare))
    return 0


if __name__ == "__main__":
    sys.exit(main())
