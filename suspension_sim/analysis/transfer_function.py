"""Analytic frequency response of the linear 2-DOF quarter car (SPEC sec. 1 with F_d = c_s z_def').

Independent truth for the simulated frequency response: per frequency the equations

    (m_s s^2 + c_s s + k_s) Z_s - (c_s s + k_s) Z_u = 0
    -(c_s s + k_s) Z_s + (m_u s^2 + c_s s + k_s + k_t) Z_u = k_t Z_r

are solved exactly for Z_s/Z_r and Z_u/Z_r, with s = j 2 pi f.
"""
from __future__ import annotations

import numpy as np

from suspension_common.params import check_nonnegative, check_positive

#: Response field (SuspensionState name) -> label of its gain over the road input.
RESPONSES: dict[str, str] = {
    "a_s_mps2": "zs''/zr [1/s^2]",
    "z_s_m": "zs/zr [-]",
    "z_def_m": "zdef/zr [-]",
    "z_t_m": "zt/zr [-]",
}


def quarter_car_response(frequency_hz: np.ndarray, m_s_kg: float, m_u_kg: float, k_s_n_per_m: float,
                         k_t_n_per_m: float, c_s_n_s_per_m: float) -> dict[str, np.ndarray]:
    """Complex transfer functions over z_r for every key of :data:`RESPONSES`.

    Parameters
    ----------
    frequency_hz : numpy.ndarray
        Frequencies [Hz].
    m_s_kg, m_u_kg : float
        Sprung and unsprung mass [kg], > 0.
    k_s_n_per_m, k_t_n_per_m : float
        Suspension and tire stiffness [N/m], > 0.
    c_s_n_s_per_m : float
        Linear damping coefficient [N s/m], >= 0.

    Returns
    -------
    dict of str to numpy.ndarray
        Complex gain per frequency by response: ``a_s_mps2`` [1/s^2], ``z_s_m``, ``z_def_m``
        and ``z_t_m`` [-] (tire deflection ``z_u - z_r``).

    Raises
    ------
    ParameterError
        If a mass or stiffness is not positive or ``c_s_n_s_per_m`` is negative.

    Examples
    --------
    At 0 Hz the body follows the road: gain 1, no suspension or tire deflection, no acceleration.

    >>> h = quarter_car_response(np.array([0.0]), 400.0, 40.0, 2.0e4, 2.0e5, 1500.0)
    >>> {name: abs(complex(gain[0])) for name, gain in h.items()}
    {'a_s_mps2': 0.0, 'z_s_m': 1.0, 'z_def_m': 0.0, 'z_t_m': 0.0}
    """
    m_s = check_positive("m_s_kg", m_s_kg, "kg")
    m_u = check_positive("m_u_kg", m_u_kg, "kg")
    k_s = check_positive("k_s_n_per_m", k_s_n_per_m, "N/m")
    k_t = check_positive("k_t_n_per_m", k_t_n_per_m, "N/m")
    c_s = check_nonnegative("c_s_n_s_per_m", c_s_n_s_per_m, "N s/m")
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    coupling = c_s * s + k_s
    a11 = m_s * s ** 2 + coupling
    a22 = m_u * s ** 2 + coupling + k_t
    det = a11 * a22 - coupling ** 2
    h_s = coupling * k_t / det     # Cramer's rule
    h_u = a11 * k_t / det
    return {"a_s_mps2": s ** 2 * h_s, "z_s_m": h_s, "z_def_m": h_s - h_u, "z_t_m": h_u - 1.0}
