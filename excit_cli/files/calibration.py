"""``calibration.yaml`` of ``excit calibrate`` (schema excit.calibration/1): write and read.

Every command's ``--torque-scale`` takes either a comma list k1,k2,... or such a file; the
file's ``torque_scale`` maps joint names to gains (tau = k x logged value).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from excit_cli.errors import ConfigError, SettingsError
from excit_cli.files.yamlio import read_yaml
from excit_cli.options import GAIN

CALIBRATION_SCHEMA = "excit.calibration/1"
CALIBRATION_UNITS = {
    "torque_scale": "N m (or N) per logged unit: tau = k x logged value",
    "torque_scale_std": "same as torque_scale",
    "eps_r": "fraction",
    "lag_s": "s",
    "window_s": "s, in the loaded log's clock",
    "rms_position_mismatch": "rad (revolute) or m (prismatic)",
    "payload_mass": "kg",
}


def looks_like_file(text: str) -> bool:
    """True when a ``--torque-scale`` text names a file rather than a comma list."""
    item = text.strip()
    return item.endswith((".yaml", ".yml")) or Path(item).is_file()


def calibration_yaml(doc: dict[str, Any]) -> str:
    """The file's text: ``doc`` (see :func:`excit_cli.commands.calibrate`) after schema/units."""
    full = {"schema": CALIBRATION_SCHEMA, "units": CALIBRATION_UNITS} | doc
    return str(yaml.safe_dump(full, sort_keys=False, default_flow_style=None))


def read_torque_scale(path: str | Path, joint_names: tuple[str, ...]) -> list[float]:
    """The gains of a calibration file, in ``joint_names`` order.

    Raises:
        ConfigError: not such a file, a joint missing, or a gain that is not a positive number.
    """
    path = Path(path.strip() if isinstance(path, str) else path)
    doc = read_yaml(path)
    if not isinstance(doc, dict) or doc.get("schema") != CALIBRATION_SCHEMA:
        raise ConfigError(
            path,
            f"not a calibration file (expected schema: {CALIBRATION_SCHEMA}, written by "
            "excit calibrate); --torque-scale takes such a file or a list k1,k2,...",
        )
    gains = doc.get("torque_scale")
    if not isinstance(gains, dict):
        raise ConfigError(path, "torque_scale must map each joint to its gain")
    out = []
    for name in joint_names:
        value = gains.get(name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            shown = "missing" if value is None else repr(value)
            raise ConfigError(
                path,
                f"torque_scale of {name} is {shown}; every joint needs a positive gain "
                f"(joints: {', '.join(joint_names)})",
            )
        try:
            out.append(GAIN.check(float(value), f"torque_scale of {name}"))
        except SettingsError as exc:
            raise ConfigError(path, exc.message) from None
    return out
