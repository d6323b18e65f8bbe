"""Plant presets: YAML params files in config/presets/<name>.yaml."""
from __future__ import annotations

from pathlib import Path

from ..params import ParameterError, check_choice, config_path, load_params_file
from .quarter_car import QuarterCarParams

PRESET_DIR = config_path("presets")


def list_presets() -> list[str]:
    return sorted(p.stem for p in PRESET_DIR.glob("*.yaml"))


def load_preset(name_or_path: str | Path) -> QuarterCarParams:
    """A preset by name (``sedan_mr``) or by path to a params file of the same form."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        check_choice("plant preset", str(name_or_path), list_presets())
        path = PRESET_DIR / f"{name_or_path}.yaml"
    elif not path.is_file():
        raise ParameterError(f"plant preset file {path} does not exist")
    d = load_params_file(path)
    return QuarterCarParams.from_params(d, name=d.get("name", path.stem))
