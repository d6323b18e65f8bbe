"""A plant state that went non-finite: the one error every offline path stops with.

The RK4 integrator diverges (and then gives inf/NaN) when a stiff mode is beyond its
stability limit (omega h > 2 sqrt 2 for an undamped mode, c h / m > 2.785 for a damped
one), or when a value is so large that its products overflow. Either way the numbers
after that step mean nothing, so an offline run, the batch and a study stop at the first
non-finite sample and say which step, which fields and which parameters to suspect.
The simulator node FAULTs on the same condition with the same words.
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from suspension_common.params import ParameterError

#: Said where no parameter stands out (an FE corner, a nonlinear term, the road input).
GENERIC_HINT = ("check the plant preset's rates and masses (spring, tire, end stops, damper c0), its scales, and the "
                "road (amplitude, n_max_cpm, grid_step_m); a stiffer plant needs more substeps or a shorter "
                "control_period_s")

#: RK4's stability limits on the imaginary axis (undamped mode, omega h) and the real axis (damped, c h / m).
RK4_LIMIT_OSCILLATORY = 2.0 * math.sqrt(2.0)
RK4_LIMIT_REAL = 2.785


class NonFiniteStateError(ParameterError):
    """The plant state went non-finite (inf or NaN) at a step of a run.

    A ParameterError, so every tool prints it as its one line and exits non-zero: its cause
    is a parameter (or a combination of them) that the integrator cannot follow.

    Attributes
    ----------
    where : str
        Which plant, scenario or run.
    step : int
        The first sample k that holds a non-finite value.
    t_s : float
        Its simulated time k * control_period_s [s].
    fields : tuple of str
        The state fields that are non-finite there, in record order.
    """

    def __init__(self, where: str, step: int, t_s: float, fields: Sequence[str], hint: str = GENERIC_HINT):
        self.where, self.step, self.t_s, self.fields, self.hint = where, int(step), float(t_s), tuple(fields), hint
        super().__init__(f"{where}: plant state went non-finite at step {self.step} (t = {self.t_s:g} s: "
                         f"{', '.join(self.fields)}); {hint}")

    def __reduce__(self):
        """Pickle by the constructor's arguments (a Dask worker sends it to the client)."""
        return type(self), (self.where, self.step, self.t_s, self.fields, self.hint)


def first_nonfinite_row(record: np.ndarray) -> int | None:
    """Index of the first row of a 2-D record with a non-finite value, or None when every value is finite.

    Examples
    --------
    >>> first_nonfinite_row(np.array([[0.0, 1.0], [2.0, np.inf], [np.nan, 3.0]]))
    1
    >>> first_nonfinite_row(np.ones((3, 2))) is None
    True
    """
    finite = np.isfinite(record).all(axis=1)
    return None if finite.all() else int(np.argmin(finite))


def check_finite_record(record: np.ndarray, names: Sequence[str], where: str, dt_s: float, *,
                        first_step: int = 0, hint: str = GENERIC_HINT) -> None:
    """Raise :class:`NonFiniteStateError` for the first non-finite row of an (n, len(names)) record.

    Row i is step ``first_step + i`` at t = step * ``dt_s``; ``names`` are the columns' fields.

    Examples
    --------
    >>> rec = np.array([[0.0, 0.0], [0.1, 0.5], [0.2, np.nan]])
    >>> check_finite_record(rec, ("t_s", "z_s_m"), "run", 0.1, hint="check x")
    Traceback (most recent call last):
        ...
    suspension_sim.nonfinite.NonFiniteStateError: run: plant state went non-finite at step 2 (t = 0.2 s: z_s_m); check x
    """
    row = first_nonfinite_row(record)
    if row is not None:
        step = first_step + row
        bad = [name for name, value in zip(names, record[row]) if not math.isfinite(value)]
        raise NonFiniteStateError(where, step, step * dt_s, bad, hint)


def check_finite_runs(record: np.ndarray, names: Sequence[str], where: str, dt_s: float, *,
                      first_step: int = 0, hint: str = GENERIC_HINT) -> None:
    """:func:`check_finite_record` of a batch's (n_runs, len(names), n_steps) record: its first non-finite run.

    Examples
    --------
    Run 1 goes non-finite at its column 2, which is step 3 when column 0 is step 1:

    >>> rec = np.zeros((3, 1, 4)); rec[1, 0, 2] = rec[2, 0, 0] = np.inf
    >>> try:
    ...     check_finite_runs(rec, ("z_s_m",), "batch", 0.5, first_step=1)
    ... except NonFiniteStateError as exc:
    ...     print(exc.where, exc.step, exc.t_s, exc.fields)
    batch run 1 (2 of 3 runs non-finite) 3 1.5 ('z_s_m',)
    """
    finite = np.isfinite(record).all(axis=(1, 2))
    if not finite.all():
        run = int(np.argmin(finite))
        check_finite_record(record[run].T, names, f"{where} run {run} ({finite.size - int(finite.sum())} of "
                            f"{finite.size} runs non-finite)", dt_s, first_step=first_step, hint=hint)


def stiffness_hint(params, step_s: float) -> str:
    """What to suspect, from the quarter car's stiffest linear modes at the RK4 substep ``step_s`` [s].

    Each rate over the mass it acts on gives a stability number (omega h for a spring,
    c h / m for a damper); those beyond RK4's limit are named with their values. Where
    none is (or the plant is not a quarter car), :data:`GENERIC_HINT`.
    """
    from .plant import kernel
    from .plant.quarter_car import QuarterCarParams

    if not isinstance(params, QuarterCarParams):
        return GENERIC_HINT
    p = params.kernel_arrays()[0]
    m_s, m_u, ratio2 = p[kernel.P_SPRUNG_MASS], p[kernel.P_UNSPRUNG_MASS], p[kernel.P_MOTION_RATIO] ** 2
    reduced = m_s * m_u / (m_s + m_u)          # the mass a force between body and wheel acts on
    springs = (("tire.rate_n_per_m", p[kernel.P_TIRE_RATE], "unsprung_mass_kg", m_u),
               ("spring.rate_n_per_m", p[kernel.P_SPRING_RATE] * ratio2, "the reduced mass", reduced),
               ("end_stops.rate_n_per_m", p[kernel.P_END_STOP_RATE] * p[kernel.P_END_STOPS], "the reduced mass",
                reduced))
    dampers = (("tire.damping_n_s_per_m", p[kernel.P_TIRE_DAMPING], "unsprung_mass_kg", m_u),
               ("the damper's slope (c0 + current_max_a fc c1 + bleed)", _damper_slope(p) * ratio2,
                "the reduced mass", reduced))
    with np.errstate(all="ignore"):
        numbers = [(np.sqrt(rate / mass) * step_s, RK4_LIMIT_OSCILLATORY, name, rate, on)
                   for name, rate, on, mass in springs]
        numbers += [(rate / mass * step_s, RK4_LIMIT_REAL, name, rate, on) for name, rate, on, mass in dampers]
    beyond = [f"{name} = {rate:g} on {on} gives {number:.3g} > {limit:.3g}"
              for number, limit, name, rate, on in numbers if not number <= limit]
    if not beyond:
        return GENERIC_HINT
    return (f"RK4 substep {step_s:g} s is beyond the stability limit: {'; '.join(beyond)}; lower those values, "
            "or raise substeps / shorten control_period_s")


def _damper_slope(p: np.ndarray) -> float:
    """The steepest force-velocity slope of the packed damper law [N s/m], the stiffer side."""
    from .plant import kernel

    i_max = p[kernel.P_CURRENT_MAX]
    slopes = []
    for side in (kernel.P_DAMPER, kernel.P_DAMPER + len(kernel.DAMPER_TERMS)):
        c0, _, fc, c1, _, dc, _ = p[side:side + len(kernel.DAMPER_TERMS)]
        slopes.append(abs(c0) + abs(i_max * fc * c1) + max(dc, 0.0))
    return max(slopes)
