"""Plant presets: YAML params files in config/presets/<name>.yaml, quarter car or FE corner."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

from suspension_common.params import config_names, config_path, load_params_file, resolve_config_file
from .fe_corner import FECornerParams
from .quarter_car import QuarterCarParams

PRESET_DIR = config_path("presets")


def list_plant_presets() -> list[str]:
    """Names of the shipped plant presets (config/presets/*.yaml)."""
    return config_names("presets")


def load_plant_preset(name_or_path: str | Path) -> QuarterCarParams | FECornerParams:
    """A preset by name (``sedan_mr``) or by path: an FE corner when it names an FE ``model``, else a quarter car."""
    path = resolve_config_file("presets", name_or_path, "plant preset")
    d = load_params_file(path)
    with d.errors():                 # a bad value names the preset file
        return plant_from_params(d, name=d.get("name", path.stem))


def plant_from_params(d: Mapping[str, Any], name: str) -> QuarterCarParams | FECornerParams:
    """A plant from the nested ``ros__parameters`` of a preset.

    An FE corner when they name an FE ``model``, else a quarter car.
    """
    cls = FECornerParams if "model" in d else QuarterCarParams
    return cls.from_params(d, name=name)
