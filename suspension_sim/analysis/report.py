"""Human-readable report: Markdown with PNGs embedded by relative path, and the same as HTML.

A report is a list of blocks (headings, paragraphs, tables, images) rendered twice, so the
two formats always hold the same content and a reader needs neither Python nor a viewer
beyond a browser or a Markdown preview.
"""
from __future__ import annotations

import html
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

from suspension_common.params import ParameterError
from .metrics import METRIC_INFO
from .scenario_matrix import summary_table, write_csv
from .transfer_function import RESPONSES


@dataclass
class Report:
    """A report under construction: add blocks in reading order, then :meth:`write` it.

    Parameters
    ----------
    title : str
        Title (the page's only level-1 heading).
    blocks : list of (str, object), optional
        Blocks so far, as the ``heading``/``paragraph``/``table``/``image`` methods add them.
    """

    title: str
    blocks: list[tuple[str, object]] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        """Add a heading.

        Parameters
        ----------
        text : str
            Heading text.
        level : int, optional
            2 for sections, 3 for subsections.
        """
        self.blocks.append(("heading", (level, text)))

    def paragraph(self, text: str) -> None:
        """Add a paragraph of plain text (escaped in HTML, verbatim in Markdown)."""
        self.blocks.append(("paragraph", text))

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
        """Add a table; cells are formatted by :func:`format_cell`.

        Parameters
        ----------
        header : sequence of str
            Column titles.
        rows : sequence of sequence
            Rows of cells, each as long as ``header``.

        Raises
        ------
        ParameterError
            If a row's length differs from the header's.
        """
        for row in rows:
            if len(row) != len(header):
                raise ParameterError(f"table row {list(row)} has {len(row)} cells; the header has {len(header)}")
        self.blocks.append(("table", (list(header), [list(r) for r in rows])))

    def image(self, path: str | Path, caption: str) -> None:
        """Add an image with a caption.

        Parameters
        ----------
        path : str or pathlib.Path
            The image file, embedded by its path relative to the report's folder.
        caption : str
            Caption (also the HTML ``alt`` text).
        """
        self.blocks.append(("image", (Path(path), caption)))

    def to_markdown(self, folder: Path) -> str:
        """Render as Markdown.

        Parameters
        ----------
        folder : pathlib.Path
            Where the page will lie; image paths are made relative to it.

        Returns
        -------
        str
            The Markdown text.
        """
        out = [f"# {self.title}", ""]
        for kind, value in self.blocks:
            if kind == "heading":
                level, text = value
                out += ["#" * level + " " + text, ""]
            elif kind == "paragraph":
                out += [value, ""]
            elif kind == "table":
                header, rows = value
                out.append("| " + " | ".join(header) + " |")
                out.append("|" + "---|" * len(header))
                out += ["| " + " | ".join(format_cell(c) for c in row) + " |" for row in rows]
                out.append("")
            else:
                path, caption = value
                out += [f"![{caption}]({_relative(path, folder)})", "", f"*{caption}*", ""]
        return "\n".join(out)

    def to_html(self, folder: Path) -> str:
        """Render as a self-contained HTML page (styles inline, images linked), as :meth:`to_markdown`."""
        esc = html.escape
        out = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'>", f"<title>{esc(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:70em;margin:auto}"
               "table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:right}"
               "img{max-width:100%}</style></head><body>", f"<h1>{esc(self.title)}</h1>"]
        for kind, value in self.blocks:
            if kind == "heading":
                level, text = value
                out.append(f"<h{level}>{esc(text)}</h{level}>")
            elif kind == "paragraph":
                out.append(f"<p>{esc(value)}</p>")
            elif kind == "table":
                header, rows = value
                out.append("<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in header) + "</tr>")
                out += ["<tr>" + "".join(f"<td>{esc(format_cell(c))}</td>" for c in row) + "</tr>" for row in rows]
                out.append("</table>")
            else:
                path, caption = value
                out.append(f"<figure><img src='{esc(_relative(path, folder))}' alt='{esc(caption)}'>"
                           f"<figcaption>{esc(caption)}</figcaption></figure>")
        out.append("</body></html>")
        return "\n".join(out)

    def write(self, folder: str | Path, stem: str = "report") -> tuple[Path, Path]:
        """Write ``<stem>.md`` and ``<stem>.html`` into ``folder`` (created if missing).

        Parameters
        ----------
        folder : str or pathlib.Path
            Output folder.
        stem : str, optional
            File name without suffix.

        Returns
        -------
        (pathlib.Path, pathlib.Path)
            The Markdown and the HTML file.
        """
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        md, page = folder / f"{stem}.md", folder / f"{stem}.html"
        md.write_text(self.to_markdown(folder))
        page.write_text(self.to_html(folder))
        return md, page


def format_cell(value: object) -> str:
    """Numbers to 4 significant digits; everything else as text.

    Parameters
    ----------
    value : object
        A table cell.

    Returns
    -------
    str
        ``f"{value:.4g}"`` for a float, ``str(value)`` otherwise.
    """
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _relative(path: Path, folder: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), Path(folder).resolve())).as_posix()


def matrix_report(results, folder: str | Path,
                  title: str = "Scenario matrix") -> tuple[Path, Path]:
    """Report of a scenario-matrix run: CSV, summary table, bar charts, time histories, saved runs.

    Parameters
    ----------
    results : sequence of RunResult
        Results of :func:`.scenario_matrix.run_matrix`.
    folder : str or pathlib.Path
        Output folder: ``scenario_matrix.csv``, ``scenario_matrix.md``/``.html`` and ``figures/``.
    title : str, optional
        Report title.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        ``scenario_matrix.md`` and ``scenario_matrix.html``.
    """
    from . import plots  # matplotlib (~0.4 s) only when figures are drawn
    folder = Path(folder)
    fig_dir = folder / "figures"
    csv_path = write_csv(results, folder / "scenario_matrix.csv")
    scenarios = list(dict.fromkeys(r.scenario for r in results))
    controllers = list(dict.fromkeys(r.controller for r in results))
    plants = list(dict.fromkeys(r.plant for r in results))
    rep = Report(title)
    rep.heading("Summary")
    rep.paragraph(f"{len(controllers)} controllers ({', '.join(controllers)}) x {len(scenarios)} scenarios "
                  f"({', '.join(scenarios)}) on plant(s) {', '.join(plants)}; every metric of every run is in "
                  f"{_relative(csv_path, folder)}.")
    rep.heading("Results")
    rep.table(*summary_table(results))
    rep.heading("Comparison plots")
    for plant in plants:
        rows = [r.row() for r in results if r.plant == plant]
        path = plots.plot_metric_bars(rows, ("a_w_rms_mps2", "z_def_peak_m", "tire_load_rms_ratio", "z_t_peak_m"),
                                      fig_dir / f"metrics_{plant}.png", f"{plant}: metrics per scenario and controller")
        rep.image(path, f"{plant}: comfort, stroke and road-holding metrics per scenario and controller")
    rep.heading("Time histories")
    for scenario in scenarios:
        runs = {r.controller: r.trajectory.columns for r in results if r.scenario == scenario}
        path = plots.plot_time_histories(runs, scenario, fig_dir / f"time_{scenario}.png")
        rep.image(path, f"{scenario}: body acceleration, deflections and damper current")
    rep.heading("Saved runs")
    saved = [[r.scenario, r.controller, _relative(r.saved, folder)] for r in results if r.saved is not None]
    if saved:
        rep.table(["scenario", "controller", "file"], saved)
    else:
        rep.paragraph("Runs were not saved (use --save bag or --save npz).")
    rep.heading("Metric definitions")
    rep.table(["metric", "unit", "meaning"], [[m, u, d] for m, (u, d) in METRIC_INFO.items()])
    return rep.write(folder, "scenario_matrix")


def frequency_report(folder: str | Path, current_map=None, controller_map=None, grid=None,
                     reference: dict | None = None, reference_label: str = "analytic",
                     title: str = "Frequency response") -> tuple[Path, Path]:
    """Report of open-loop (per current) and/or closed-loop (per controller) gain maps.

    Writes the CSVs, one figure per amplitude and map, and a table of each curve's resonance peaks.

    Parameters
    ----------
    folder : str or pathlib.Path
        Output folder: ``frequency_response_<kind>.csv``, ``frequency_response.md``/``.html`` and ``figures/``.
    current_map : GainMap, optional
        Open-loop map (:func:`.frequency_response.current_map`); its first and last currents
        are drawn as passive references beside the controllers.
    controller_map : GainMap, optional
        Closed-loop map (:func:`.frequency_response.controller_map`).
    grid : FrequencyGrid, optional
        Grid of the maps, to describe the transient and fit window in the method section.
    reference : dict of str to numpy.ndarray, optional
        Response field -> |gain| per frequency drawn dashed in every figure (e.g. the linear model).
    reference_label : str, optional
        Legend label of ``reference``.
    title : str, optional
        Report title.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        ``frequency_response.md`` and ``frequency_response.html``.

    Raises
    ------
    ParameterError
        If neither map is given.
    """
    from . import plots  # matplotlib (~0.4 s) only when figures are drawn

    folder = Path(folder)
    fig_dir = folder / "figures"
    maps = [m for m in (current_map, controller_map) if m is not None]
    if not maps:
        raise ParameterError("frequency_report needs current_map or controller_map")
    rep = Report(title)
    rep.heading("Method")
    first = maps[0]
    text = (f"Stepped sine: one run per point from equilibrium, z_r = Y sin(2 pi f t), {len(first.frequencies_hz)} "
            f"frequencies {first.frequencies_hz[0]:g}-{first.frequencies_hz[-1]:g} Hz (log-spaced), amplitudes "
            f"{', '.join(f'{a * 1000:g} mm' for a in first.amplitudes_m)}. Gain = first-harmonic phasor of the "
            "response / that of z_r, least-squares sin/cos/offset fit over whole periods after the transient")
    if grid is not None:
        text += (f" (transient max({grid.settle_periods:g} periods, {grid.settle_time_s:g} s); fit over at least "
                 f"{grid.fit_periods} periods and {grid.min_fit_time_s:g} s)")
    rep.paragraph(text + ".")
    for m, heading, what in ((current_map, "Open-loop map per current", "constant current"),
                             (controller_map, "Closed-loop map per controller", "controller")):
        if m is None:
            continue
        rep.heading(heading)
        csv_path = m.write_csv(folder / f"frequency_response_{m.kind}.csv")
        rep.paragraph(f"One curve per {what}; numbers (gain and phase) in {_relative(csv_path, folder)}.")
        for amp in m.amplitudes_m:
            curves = {label: m.magnitude(label, amp) for label in m.labels}
            if m is controller_map and current_map is not None:
                # Passive soft and hard references from the open-loop map, as in the MR study's figures.
                for label in (current_map.labels[0], current_map.labels[-1]):
                    if amp in current_map.amplitudes_m:
                        curves[f"passive {label}"] = current_map.magnitude(label, amp)
            path = plots.plot_gain_map(m.frequencies_hz, curves, f"{heading}, Y = {amp * 1000:g} mm",
                                       fig_dir / f"gain_{m.kind}_{amp * 1000:g}mm.png", reference, reference_label)
            rep.image(path, f"{heading}, amplitude {amp * 1000:g} mm")
        rows = []
        for label in m.labels:
            for amp in m.amplitudes_m:
                mag = m.magnitude(label, amp)
                row: list[object] = [label, f"{amp * 1000:g}"]
                for r in RESPONSES:
                    i = int(mag[r].argmax())
                    row += [float(mag[r][i]), float(m.frequencies_hz[i])]
                rows.append(row)
        rep.paragraph("Peak gain of each curve and the frequency where it occurs:")
        rep.table([m.kind, "Y [mm]"] + [h for r in RESPONSES for h in (f"peak {RESPONSES[r]}", "at [Hz]")], rows)
    return rep.write(folder, "frequency_response")
