"""Passive damper families of a study: the references a semi-active law is judged against.

A semi-active damper cannot be softer than its off-state, so the MR damper at constant
currents alone says nothing about the best passive damper that could be fitted. A study
names any of three families (``controllers`` section of the study file):

* ``mr_current`` (``passive_currents_a``): the plant's own damper at constant currents [A];
* ``linear`` (``passive_families.linear``): linear dampers over a grid of wheel-level
  damping ratios ``zeta`` of the body mode (:func:`.equivalent_damping.linear_damping_for_zeta`
  on each plant variant), with rebound / compression coefficients in a given ratio whose
  mean is the coefficient of ``zeta`` (the mean is what a symmetric sinusoidal stroke
  dissipates: half a cycle in each direction);
* ``valved`` (``passive_families.valved``): the digressive valved damper of a plant preset
  with every force coefficient (``*_n_s_per_m``) times each ``force_scale``, knees unchanged.

A ``linear`` or ``valved`` member replaces the plant's damper by its own (flat damper
parameters, part of the run's definition) and commands nothing (0 A). On a vehicle it does
so at all four corners (:mod:`.vehicle`): :func:`member_damper` of each axle's corner, the
linear member designed on that corner at the body load it carries in the vehicle.
"""
from __future__ import annotations

from typing import Any, Mapping

from suspension_common.params import (ParameterError, check_positive, check_range, flatten, load_params_file,
                                      resolve_config_file, unflatten, unknown_names_message)
from ..analysis.equivalent_damping import linear_damping_for_zeta
from ..plant.dampers import damper_from_params

FAMILIES = ("mr_current", "linear", "valved")
#: Keys of ``controllers.passive_families`` and of each family.
FAMILY_KEYS = {"linear": ("zeta", "rebound_to_compression"), "valved": ("damper", "force_scale")}
#: Damping ratios above this are refused (a typo, e.g. a coefficient given as zeta).
ZETA_MAX = 10.0


def mr_current_label(current_a: float) -> str:
    """Label of a constant current, e.g. ``"passive 0.5 A"``."""
    return f"passive {current_a:g} A"


def _check_keys(d: Any, allowed, where: str) -> dict:
    if not isinstance(d, Mapping):
        raise ParameterError(f"{where} = {d!r} must be a mapping with keys {', '.join(allowed)}")
    unknown = sorted(set(d) - set(allowed))
    if unknown:
        raise ParameterError(f"{where}: {unknown_names_message(unknown, allowed, 'key')}")
    return dict(d)


def _numbers(value: Any, where: str) -> list[float]:
    values = value if isinstance(value, (list, tuple)) else [value]
    if not values:
        raise ParameterError(f"{where} is empty; at least one value is required")
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ParameterError(f"{where}: {v!r} is not a number; a list of numbers is required")
    return [float(v) for v in values]


def linear_damper(plant, zeta: float, rebound_to_compression: float = 1.0) -> dict[str, Any]:
    """Flat damper parameters of the linear damper of wheel-level damping ratio ``zeta`` on ``plant``.

    Parameters
    ----------
    plant : QuarterCarParams
        The plant variant (its spring, masses and strut geometry set the critical damping).
    zeta : float
        Damping ratio [-] of the mean of the rebound and compression coefficients.
    rebound_to_compression : float, optional
        Rebound coefficient / compression coefficient [-].

    Returns
    -------
    dict of str to object
        ``{"type": "linear", "rebound_n_s_per_m": ..., "compression_n_s_per_m": ...}`` (strut level, N s/m).

    Examples
    --------
    >>> from suspension_sim.plant import load_plant_preset
    >>> d = linear_damper(load_plant_preset("sedan_mr"), 0.5, rebound_to_compression=3.0)
    >>> round(d["rebound_n_s_per_m"] / d["compression_n_s_per_m"], 12), round(d["compression_n_s_per_m"], 2)
    (3.0, 2117.07)
    """
    c = linear_damping_for_zeta(plant, zeta)
    compression = 2.0 * c / (1.0 + rebound_to_compression)
    return {"type": "linear", "rebound_n_s_per_m": rebound_to_compression * compression,
            "compression_n_s_per_m": compression}


def member_damper(member: Any, plant) -> tuple:
    """The flat damper parameters (sorted pairs) a linear or valved member puts on ``plant``.

    One code path for the quarter car and each corner of a vehicle.

    Parameters
    ----------
    member : ControllerSetting or VehicleSetting
        A ``linear`` or ``valved`` member (its ``family``, ``family_value``, ``per_plant`` and ``damper``).
    plant : QuarterCarParams
        The quarter car it goes on (a vehicle's corner at the body mass it carries): a linear
        member's coefficients are designed on it, a valved member's damper is its own.

    Returns
    -------
    tuple of (str, object)
        The flat damper parameters, sorted.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> from suspension_sim.plant import load_plant_preset
    >>> member = SimpleNamespace(family="linear", family_value=0.5, per_plant=(("rebound_to_compression", 1.0),))
    >>> dict(member_damper(member, load_plant_preset("sedan_mr")))["type"]
    'linear'
    """
    if member.family == "linear":
        ratio = dict(member.per_plant)["rebound_to_compression"]
        return tuple(sorted(linear_damper(plant, member.family_value, ratio).items()))
    return member.damper


def scaled_damper(damper: Mapping[str, Any], scale: float) -> dict[str, Any]:
    """A damper section with every force coefficient (``*_n_s_per_m``, nested too) times ``scale``.

    Parameters
    ----------
    damper : mapping
        A preset's ``damper`` section (nested or flat).
    scale : float
        Factor [-] of the coefficients; knees and every other entry stay.

    Returns
    -------
    dict of str to object
        The flat (dotted) damper parameters.
    """
    return {k: v * scale if k.endswith("_n_s_per_m") and isinstance(v, (int, float)) and not isinstance(v, bool)
            else v for k, v in flatten(damper).items()}


def family_members(spec: Mapping[str, Any], where: str) -> list[dict[str, Any]]:
    """The linear and valved members named by a study's ``passive_families`` section.

    Parameters
    ----------
    spec : mapping
        ``{"linear": {"zeta": [...], "rebound_to_compression": r}, "valved": {"damper": preset,
        "force_scale": [...]}}``, either family optional.
    where : str
        Name of the section in error messages.

    Returns
    -------
    list of dict
        Keyword arguments of one :class:`.design.ControllerSetting` each (label, family,
        family_value, and ``damper`` (valved) or ``per_plant`` (linear: designed on each plant)).

    Raises
    ------
    ParameterError
        If a key is unknown, a value is not a number or out of range, or the valved preset's
        damper is not ``type: valved``.
    """
    spec = _check_keys(spec, tuple(FAMILY_KEYS), where)
    out = []
    if "linear" in spec:
        lin = _check_keys(spec["linear"], FAMILY_KEYS["linear"], f"{where}.linear")
        if "zeta" not in lin:
            raise ParameterError(f"{where}.linear: required key 'zeta' (damping ratios) is missing")
        ratio = check_positive(f"{where}.linear.rebound_to_compression", lin.get("rebound_to_compression", 1.0))
        for zeta in _numbers(lin["zeta"], f"{where}.linear.zeta"):
            check_range(f"{where}.linear.zeta", zeta, 0.0, ZETA_MAX)
            out.append({"label": f"linear zeta={zeta:g}", "family": "linear", "family_value": zeta,
                        "per_plant": (("rebound_to_compression", ratio),)})
    if "valved" in spec:
        val = _check_keys(spec["valved"], FAMILY_KEYS["valved"], f"{where}.valved")
        for key in FAMILY_KEYS["valved"]:
            if key not in val:
                raise ParameterError(f"{where}.valved: required key '{key}' is missing")
        path = resolve_config_file("presets", val["damper"], "plant preset")
        damper = load_params_file(path).get("damper", {})
        if not isinstance(damper, Mapping) or damper.get("type") != "valved":
            kind = damper.get("type") if isinstance(damper, Mapping) else damper
            raise ParameterError(f"{where}.valved.damper = {val['damper']!r}: its damper is {kind!r}; a plant "
                                 "preset whose damper is type: valved is required")
        for scale in _numbers(val["force_scale"], f"{where}.valved.force_scale"):
            flat = scaled_damper(damper, check_positive(f"{where}.valved.force_scale", scale))
            damper_from_params(unflatten(flat))      # a bad coefficient of the preset fails here, named
            out.append({"label": f"valved x{scale:g}", "family": "valved", "family_value": scale,
                        "damper": tuple(sorted(flat.items()))})
    return out
