"""Straight single-member beam models: validation problems and quick hand checks."""
from __future__ import annotations

from typing import Any, Mapping

from suspension_common.params import check_choice
from .loader import build_model
from .model import FrameModel

#: End conditions as restrained local (u, v, theta); "roller" frees the axial DOF.
END_CONDITIONS = {"free": (), "pinned": ("u", "v"), "roller": ("v",), "clamped": ("u", "v", "theta"),
                  "guided": ("v", "theta")}


def straight_beam(length_m: float, n_elements: int, material: Mapping[str, Any], section: Mapping[str, Any],
                  theory: str = "timoshenko", start: str = "pinned", end: str = "roller",
                  vertical: bool = False, support_stiffness: float | None = None,
                  mass_matrix: str = "consistent") -> FrameModel:
    """Beam from node ``A`` (origin) to ``B`` along x, or along y (a column) if ``vertical``.

    End conditions name the member's own DOFs (a roller frees the axial one either way).
    Ends are exact supports, or, with ``support_stiffness`` given, springs to ground of
    that rate on the restrained DOFs (N/m and N m/rad alike). Interior nodes are named
    ``beam.1`` ... ``beam.<n-1>``.
    """
    for name, cond in (("start", start), ("end", end)):
        check_choice(name, cond, END_CONDITIONS)
    b = (0.0, length_m) if vertical else (length_m, 0.0)
    # Local axial/transverse -> global directions.
    swap = {"u": "v", "v": "u", "theta": "theta"} if vertical else {"u": "u", "v": "v", "theta": "theta"}
    doc: dict[str, Any] = {
        "name": "beam", "theory": theory, "mass_matrix": mass_matrix,
        "materials": {"m": dict(material)}, "sections": {"s": dict(section)},
        "nodes": {"A": [0.0, 0.0], "B": list(b)},
        "members": [{"name": "beam", "from": "A", "to": "B", "elements": n_elements, "material": "m", "section": "s"}],
    }
    ends = {"A": [swap[d] for d in END_CONDITIONS[start]], "B": [swap[d] for d in END_CONDITIONS[end]]}
    if support_stiffness is None:
        doc["supports"] = {k: v for k, v in ends.items() if v}
    else:
        keys = {"u": "kx_n_per_m", "v": "ky_n_per_m", "theta": "ktheta_nm_per_rad"}
        doc["springs"] = [{"name": f"support_{k}", "i": k, **{keys[d]: support_stiffness for d in v}}
                          for k, v in ends.items() if v]
    return build_model(doc)
