"""Structural materials (strengths for safety factors and S-N curves) from config/materials.yaml."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from suspension_common.params import (ParameterError, check_choice, check_positive, check_range, config_path,
                                      load_params_file, require)


@dataclass(frozen=True)
class Material:
    """Strengths and elastic constants of a structural material (SI units)."""

    name: str
    yield_pa: float
    ultimate_pa: float
    E_pa: float
    nu: float
    rho_kgpm3: float
    endurance_ratio: float
    description: str = ""

    def safety_factors(self, von_mises_pa: float) -> tuple[float, float]:
        """(yield / stress, ultimate / stress); inf for an unstressed part.

        Examples
        --------
        >>> Material("steel", 350e6, 500e6, 210e9, 0.3, 7850.0, 0.5).safety_factors(175e6)
        (2.0, 2.857142857142857)
        """
        if von_mises_pa <= 0.0:
            return float("inf"), float("inf")
        return self.yield_pa / von_mises_pa, self.ultimate_pa / von_mises_pa


def load_materials(path: str | Path | None = None) -> dict[str, Material]:
    """Every material of config/materials.yaml (or ``path``) by name, each value checked."""
    params = load_params_file(path or config_path("materials.yaml"))
    table = require(params, "materials", str(path or "materials.yaml"))
    out = {}
    for name, p in table.items():
        w = f"materials.{name}"
        ys = check_positive(f"{w}.yield_pa", require(p, "yield_pa", w), "Pa")
        us = check_positive(f"{w}.ultimate_pa", require(p, "ultimate_pa", w), "Pa")
        if us < ys:
            raise ParameterError(f"{w}.ultimate_pa = {us} is below yield_pa = {ys}; ultimate >= yield is required")
        out[name] = Material(name, ys, us, check_positive(f"{w}.E_pa", require(p, "E_pa", w), "Pa"),
                             check_range(f"{w}.nu", require(p, "nu", w), 0.0, 0.5),
                             check_positive(f"{w}.rho_kgpm3", require(p, "rho_kgpm3", w), "kg/m^3"),
                             check_range(f"{w}.endurance_ratio", p.get("endurance_ratio", 0.5), 0.05, 1.0),
                             str(p.get("description", "")))
    return out


def get_material(name: str, path: str | Path | None = None) -> Material:
    """The material called ``name`` (a ParameterError lists the known ones)."""
    materials = load_materials(path)
    return materials[check_choice("material", name, materials)]
