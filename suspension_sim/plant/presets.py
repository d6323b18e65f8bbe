"""Plant presets: YAML params files in config/presets/<name>.yaml."""
from __future__ import annotations

from pathlib import Path

from suspension_common.params import ParameterError, config_names, config_path, load_params_file, resolve_config_file
from .quarter_car import QuarterCarParams

PRESET_DIR = config_path("presets")


def list_presets() -> list[str]:
    return config_names("presets")


def load_preset(name_or_path: str | Path) -> QuarterCarParams:
    """A preset by name (``sedan_mr``) or by path to a params file of the same form."""
    path = resolve_config_file("presets", name_or_path, "plant preset")
    d = load_params_file(path)
    if "model" in d:
        raise ParameterError(f"plant preset {path.stem} is a finite-element corner (model: {d['model']}); a "
                             "quarter-car preset is required here (FE presets run through make_simulation)")
    with d.errors():                 # a bad value names the preset file
        return QuarterCarParams.from_params(d, name=d.get("name", path.stem))
