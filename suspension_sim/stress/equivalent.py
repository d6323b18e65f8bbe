"""Equivalent (von Mises) stresses."""
from __future__ import annotations

import numpy as np


def von_mises_principal(s1, s2, s3):
    """sqrt(((s1 - s2)^2 + (s2 - s3)^2 + (s3 - s1)^2) / 2) from principal stresses."""
    s1, s2, s3 = (np.asarray(s, dtype=float) for s in (s1, s2, s3))
    return np.sqrt(0.5 * ((s1 - s2) ** 2 + (s2 - s3) ** 2 + (s3 - s1) ** 2))


def von_mises_beam(normal, shear):
    """sqrt(s^2 + 3 t^2): the principal form for a beam's plane stress (s, 0, t)."""
    normal, shear = np.asarray(normal, dtype=float), np.asarray(shear, dtype=float)
    return np.sqrt(normal ** 2 + 3.0 * shear ** 2)


def signed_von_mises(normal, shear):
    """Von Mises with the sign of its dominant part (normal s or sqrt(3) t).

    Rainflow needs a signed series to see load reversals; taking the sign of the larger
    term keeps a shear-dominated point (neutral axis) from flipping on round-off.
    """
    normal, shear = np.asarray(normal, dtype=float), np.asarray(shear, dtype=float)
    dominant = np.where(np.abs(normal) >= np.sqrt(3.0) * np.abs(shear), normal, shear)
    return np.where(dominant < 0.0, -1.0, 1.0) * von_mises_beam(normal, shear)
