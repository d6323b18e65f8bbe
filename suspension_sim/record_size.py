"""The memory an offline record may take: a run or a batch that would need more is refused up front.

A record grows with duration / control_period_s (the scenario's allowed maximum, 1e5 s at
1 ms, is 1e8 samples, about 20 GiB in memory), so an in-memory run is refused with the size
it would need, before anything is allocated, and the command-line runner streams to disk in
blocks instead (:func:`suspension_sim.runner.stream_offline`).
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import ParameterError

#: Most bytes one in-memory record (a run's Trajectory, a batch's arrays) may take: a quarter
#: of an 8 GiB machine, so a run never pushes an ordinary workstation into swap.
MAX_RECORD_BYTES = 2 * 2 ** 30


def format_bytes(n_bytes: float) -> str:
    """A size in binary units, three significant digits.

    Examples
    --------
    >>> format_bytes(17_600_000_000), format_bytes(2 * 2 ** 30), format_bytes(512)
    ('16.4 GiB', '2 GiB', '512 B')
    """
    for unit, size in (("TiB", 2 ** 40), ("GiB", 2 ** 30), ("MiB", 2 ** 20), ("KiB", 2 ** 10)):
        if n_bytes >= size:
            return f"{n_bytes / size:.3g} {unit}"
    return f"{n_bytes:g} B"


def check_record_bytes(what: str, n_bytes: float, hint: str) -> None:
    """Refuse a record of ``n_bytes`` above :data:`MAX_RECORD_BYTES`: one line with both sizes and ``hint``."""
    if n_bytes > MAX_RECORD_BYTES:
        raise ParameterError(f"{what} needs {format_bytes(n_bytes)} in memory, more than the limit of "
                             f"{format_bytes(MAX_RECORD_BYTES)} (suspension_sim.record_size.MAX_RECORD_BYTES); "
                             f"{hint}")



def check_batch_bytes(currents_a, controllers, n_fields: int, n_steps: int, substeps: int) -> None:
    """Refuse a :func:`~suspension_sim.plant.batch.simulate_batch` call whose arrays would exceed the limit.

    Its arguments as the batch takes them (one run per current row or per controller).
    Counted: the record (n_runs x n_fields x n_steps), the per-period commands it expands
    constant currents into, and the RK4 stage-time grid (n_steps x (2 substeps + 1)); all float64.
    """
    n_runs = len(controllers) if controllers is not None else (np.shape(currents_a) or (0,))[0]
    commands = controllers is None
    n_bytes = 8 * (n_runs * n_steps * (n_fields + commands) + n_steps * (2 * substeps + 2))
    check_record_bytes(f"a batch of {n_runs} runs x {n_steps} steps ({n_fields} fields)", n_bytes,
                       "run fewer runs per call or fewer steps (a study splits its runs into groups)")
