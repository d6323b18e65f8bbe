"""Build a :class:`FrameModel` from the plain-YAML FE model format of ``config/fe/``.

The format (documented in docs/fe.md) has one top-level ``fe_model`` mapping with
materials, sections, nodes, members (meshed into elements), springs, point masses,
supports and damping. Component models for stress add a ``component`` mapping that
:mod:`suspension_sim.stress.component` reads.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from suspension_common.params import (ParameterError, check_choice, check_finite, check_int, check_nonnegative,
                                      check_positive, check_range, require, resolve_config_file,
                                      unknown_names_message)
from .damping import Wiechert, rayleigh_coefficients
from .elements import THEORIES, ElementMaterial, FrameElement
from .model import DIRECTIONS, FrameModel
from .sections import section_from_params
from .springs import axial_spring, joint_spring

GROUND = "ground"
#: Keys of a spring entry: an axial spring (along the line i -> j) or a joint spring (per direction).
AXIAL_SPRING_KEYS = ("axial_n_per_m", "axial_n_s_per_m")
JOINT_SPRING_KEYS = ("kx_n_per_m", "ky_n_per_m", "ktheta_nm_per_rad", "cx_n_s_per_m", "cy_n_s_per_m",
                     "ctheta_nm_s_per_rad")
SPRING_KEYS = ("name", "i", "j", *AXIAL_SPRING_KEYS, *JOINT_SPRING_KEYS)


def resolve_model_path(name_or_path: str | Path) -> Path:
    """A path to a YAML file, or a model name under ``config/fe/`` (without ``.yaml``)."""
    return resolve_config_file("fe", name_or_path, "FE model")


def read_model_file(name_or_path: str | Path, _seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The model document, with its ``base`` model (if any) merged in.

    ``fe_model.base: <model>`` starts from another model and overrides its mappings key
    by key (lists are replaced whole).
    """
    path = resolve_model_path(name_or_path)
    if path in _seen:
        raise ParameterError(f"{path}: 'base' chain loops back to itself")
    with path.open() as fh:
        doc = yaml.safe_load(fh) or {}
    if not isinstance(doc, dict) or not isinstance(doc.get("fe_model"), dict):
        raise ParameterError(f"{path}: top-level 'fe_model' mapping is missing")
    base = doc["fe_model"].pop("base", None)
    if base is None:
        return doc
    return _merge(read_model_file(base, _seen + (path,)), doc)


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, Mapping) and isinstance(out.get(k), dict) else v
    return out


def load_fe_model(name_or_path: str | Path) -> FrameModel:
    """The FE model of a file or of a name under ``config/fe/``."""
    return build_model(read_model_file(name_or_path)["fe_model"])


def _material(p: Mapping[str, Any], where: str) -> ElementMaterial:
    nu = check_range(f"{where}.nu", require(p, "nu", where), 0.0, 0.4999)
    rho = check_nonnegative(f"{where}.rho_kgpm3", require(p, "rho_kgpm3", where), "kg/m^3")
    ve = Wiechert.from_params(p["viscoelastic"], f"{where}.viscoelastic") if "viscoelastic" in p else None
    if ve is None:
        E = check_positive(f"{where}.E_pa", require(p, "E_pa", where), "Pa")
    else:
        E = ve.E0_pa
        if "E_pa" in p and abs(check_positive(f"{where}.E_pa", p["E_pa"], "Pa") - E) > 1e-9 * E:
            raise ParameterError(f"{where}.E_pa = {p['E_pa']} contradicts E_inf + sum E_i = {E}; "
                                 "omit it or give E(0)")
    return ElementMaterial(E, nu, rho, ve)


def _xy(v: Any, where: str) -> tuple[float, float]:
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ParameterError(f"{where} = {v!r} is not allowed; [x_m, y_m] is required")
    return check_finite(f"{where}[0]", v[0]), check_finite(f"{where}[1]", v[1])


def _flag(p: Mapping[str, Any], key: str, default: bool, where: str) -> bool:
    value = p.get(key, default)
    if not isinstance(value, bool):
        raise ParameterError(f"{where}.{key} = {value!r} is not a boolean; true or false is required")
    return value


def build_model(p: Mapping[str, Any]) -> FrameModel:
    """A :class:`FrameModel` from the ``fe_model`` mapping of a model file, every value checked."""
    name = str(p.get("name", "fe_model"))
    w = f"fe_model '{name}'"
    materials = {k: _material(v, f"{w}.materials.{k}") for k, v in (p.get("materials") or {}).items()}
    sections = {k: section_from_params(v, f"{w}.sections.{k}") for k, v in (p.get("sections") or {}).items()}
    default_theory = check_choice(f"{w}.theory", p.get("theory", "timoshenko"), THEORIES)

    node_names, xy = [], []
    for k, v in (require(p, "nodes", w) or {}).items():
        node_names.append(str(k))
        xy.append(_xy(v, f"{w}.nodes.{k}"))

    elements, groups = [], {}
    for m_i, m in enumerate(p.get("members") or []):
        mw = f"{w}.members[{m_i}]"
        mname = str(m.get("name", f"member{m_i}"))
        ends = [require(m, key, mw) for key in ("from", "to")]
        for end in ends:
            if end not in node_names:
                raise ParameterError(f"{mw}: node '{end}' is unknown; nodes: {', '.join(node_names)}")
        mat = check_choice(f"{mw}.material", require(m, "material", mw), materials)
        sec = check_choice(f"{mw}.section", require(m, "section", mw), sections)
        theory = check_choice(f"{mw}.theory", m.get("theory", default_theory), THEORIES)
        n_el = check_int(f"{mw}.elements", m.get("elements", 1), 1)
        a, b = (np.array(xy[node_names.index(e)]) for e in ends)
        if np.allclose(a, b):
            raise ParameterError(f"{mw}: nodes '{ends[0]}' and '{ends[1]}' coincide; a member needs length")
        chain = [node_names.index(ends[0])]
        for k in range(1, n_el):
            node_names.append(f"{mname}.{k}")
            xy.append(tuple(a + (b - a) * k / n_el))
            chain.append(len(node_names) - 1)
        chain.append(node_names.index(ends[1]))
        groups[mname] = []
        for i, j in zip(chain[:-1], chain[1:]):
            groups[mname].append(len(elements))
            elements.append(FrameElement(i, j, tuple(xy[i]), tuple(xy[j]), materials[mat], sections[sec], theory,
                                         mname))

    index = {n: k for k, n in enumerate(node_names)}

    def node_ref(v: Any, where: str) -> int:
        if v not in index:
            raise ParameterError(f"{where} = {v!r} is an unknown node; nodes: {', '.join(node_names)}")
        return index[v]

    springs = []
    for s_i, s in enumerate(p.get("springs") or []):
        sw = f"{w}.springs[{s_i}]"
        unknown = [k for k in s if k not in SPRING_KEYS]
        if unknown:   # a misspelt rate would otherwise be a spring of rate 0
            raise ParameterError(f"{sw}: {unknown_names_message(unknown, SPRING_KEYS, 'key')}")
        sname = str(s.get("name", f"spring{s_i}"))
        i = node_ref(require(s, "i", sw), f"{sw}.i")
        j_name = s.get("j", GROUND)
        j = None if j_name == GROUND else node_ref(j_name, f"{sw}.j")
        if "axial_n_per_m" in s:
            if j is None:
                raise ParameterError(f"{sw}: an axial spring needs two nodes (j = {j_name!r})")
            rate, damping = (s.get(key, 0.0) for key in AXIAL_SPRING_KEYS)
            springs.append(axial_spring(sname, i, j, xy[i], xy[j],
                                        check_nonnegative(f"{sw}.axial_n_per_m", rate, "N/m"),
                                        check_nonnegative(f"{sw}.axial_n_s_per_m", damping, "N s/m")))
        else:
            vals = [check_nonnegative(f"{sw}.{key}", s.get(key, 0.0)) for key in JOINT_SPRING_KEYS]
            springs.append(joint_spring(sname, i, j, *vals))

    nodal_mass = np.zeros((len(node_names), 3))
    for m_i, m in enumerate(p.get("masses") or []):
        mw = f"{w}.masses[{m_i}]"
        k = node_ref(require(m, "node", mw), f"{mw}.node")
        mass = check_nonnegative(f"{mw}.m_kg", require(m, "m_kg", mw), "kg")
        nodal_mass[k] += [mass, mass, check_nonnegative(f"{mw}.J_kgm2", m.get("J_kgm2", 0.0), "kg m^2")]

    fixed = set()
    for node, dirs in (p.get("supports") or {}).items():
        k = node_ref(node, f"{w}.supports")
        dirs = [dirs] if isinstance(dirs, str) else dirs
        fixed |= {3 * k + DIRECTIONS.index(check_choice(f"{w}.supports.{node}", d, DIRECTIONS)) for d in dirs}

    mass_kind = check_choice(f"{w}.mass_matrix", p.get("mass_matrix", "consistent"), ("consistent", "lumped"))
    model = FrameModel(name, node_names, np.array(xy), elements, springs, nodal_mass, fixed,
                       lumped_mass=mass_kind == "lumped", rotary_inertia=_flag(p, "rotary_inertia", True, w),
                       groups=groups)
    damping = p.get("damping") or {}
    if "modal_ratio" in damping:
        model.modal_damping_ratio = check_range(f"{w}.damping.modal_ratio", damping["modal_ratio"], 0.0, 1.0)
    if "rayleigh" in damping:
        r = damping["rayleigh"]
        if "ratio" in r:
            model.rayleigh = rayleigh_coefficients(r["ratio"], require(r, "f1_hz", f"{w}.damping.rayleigh"),
                                                   require(r, "f2_hz", f"{w}.damping.rayleigh"))
        else:
            where = f"{w}.damping.rayleigh"
            model.rayleigh = (check_nonnegative(f"{where}.alpha", require(r, "alpha", where)),
                              check_nonnegative(f"{where}.beta", require(r, "beta", where)))
    return model
