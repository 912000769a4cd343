"""The calibration file: per-taxel offset and gain as YAML, one file per pair of pads.

    format: cableroute-tactile-calibration/1
    device: pads-cell1            # free text: which pads these numbers belong to
    created_utc: "2026-12-13T03:00:00Z"
    load_n_per_pad: 2.0           # the known load used, spread evenly over a pad's 20 taxels
    full_scale_counts: 4095       # counts at the top of the range (saturation)
    frames: {unloaded: 200, loaded: 200}
    pads:                         # pad 0 (−y finger), pad 1 (+y finger)
      - offset_counts:            # 5 rows (i along x_E) of 4 values (j along z_E)
          - [1000.0, 1001.5, 998.0, 1002.0]
          ...
        gain_n_per_count:
          - [0.0021, 0.0020, 0.0022, 0.0019]
          ...
      - offset_counts: ...
        gain_n_per_count: ...

Forces are f = gain × (counts − offset) in N (services.tactile_gateway.calibration). The
file holds no secrets and belongs next to the cell file (deploy/cells/), not in the image.
"""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from services.tactile_gateway.calibration import Calibration
from shared import tactile_layout as layout
from shared.errors import ConfigError
from shared.strict_yaml import describe, load_yaml

FORMAT = "cableroute-tactile-calibration/1"


def calibration_to_data(
    cal: Calibration,
    *,
    device: str,
    load_n_per_pad: float,
    n_unloaded: int,
    n_loaded: int,
    created: dt.datetime,
) -> dict[str, Any]:
    """The file's content as plain data."""
    return {
        "format": FORMAT,
        "device": device,
        "created_utc": created.astimezone(dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "load_n_per_pad": float(load_n_per_pad),
        "full_scale_counts": int(cal.full_scale_counts),
        "frames": {"unloaded": int(n_unloaded), "loaded": int(n_loaded)},
        "pads": [
            {
                "offset_counts": cal.offset_counts[p].tolist(),
                "gain_n_per_count": cal.gain_n_per_count[p].tolist(),
            }
            for p in range(layout.N_PADS)
        ],
    }


def calibration_from_data(data: Any, source: str) -> Calibration:
    """Check plain data against the format; raise ConfigError naming the field."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: expected a mapping at the top level")
    if data.get("format") != FORMAT:
        raise ConfigError(f"{source}: format must be {FORMAT!r}, got {data.get('format')!r}")
    pads = data.get("pads")
    if not isinstance(pads, list) or len(pads) != layout.N_PADS:
        raise ConfigError(f"{source}: pads must be a list of {layout.N_PADS} entries")
    full_scale = data.get("full_scale_counts")
    if not isinstance(full_scale, int) or isinstance(full_scale, bool):
        raise ConfigError(f"{source}: full_scale_counts must be an integer")
    arrays: dict[str, list[Any]] = {"offset_counts": [], "gain_n_per_count": []}
    for p, pad in enumerate(pads):
        if not isinstance(pad, dict):
            raise ConfigError(f"{source}: pads[{p}] must be a mapping")
        for name, values in arrays.items():
            try:
                array = np.asarray(pad[name], dtype=np.float64)
            except KeyError:
                raise ConfigError(f"{source}: pads[{p}].{name} is missing") from None
            except (TypeError, ValueError) as exc:
                raise ConfigError(f"{source}: pads[{p}].{name}: {exc}") from None
            if array.shape != layout.SHAPE[1:]:
                raise ConfigError(
                    f"{source}: pads[{p}].{name} must be {layout.N_ALONG_X} rows of "
                    f"{layout.N_ALONG_Z} numbers, got shape {array.shape}"
                )
            values.append(array)
    try:
        return Calibration(
            offset_counts=np.stack(arrays["offset_counts"]),
            gain_n_per_count=np.stack(arrays["gain_n_per_count"]),
            full_scale_counts=full_scale,
        )
    except ValueError as exc:
        raise ConfigError(f"{source}: {exc}") from None


def load_calibration(path: Path) -> Calibration:
    """Read a calibration file; ConfigError if it is missing or wrong."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read calibration file: {exc.strerror}") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {describe(exc)}") from None
    return calibration_from_data(data, str(path))


def save_calibration(path: Path, data: dict[str, Any]) -> None:
    """Write the file atomically (a temporary file renamed over the old one)."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(yaml.safe_dump(data, sort_keys=False, width=100), encoding="utf-8")
    tmp.replace(path)
