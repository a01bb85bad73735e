"""Robots and configs shipped with excit, and references to packaged robot descriptions.

A shipped robot is ``robots/NAME.urdf`` with its body config ``configs/NAME_body.yaml``. A
reference ``robots/NAME.ref.yaml`` names a URDF inside an installed package (for example
``example-robot-data``, whose wheel installs URDFs under ``cmeel.prefix/share``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

from excit_cli.errors import ConfigError, MissingPackageError, UnknownChoiceError
from excit_cli.yamlio import read_yaml

DEFAULT_ROBOT = "co605"


def data_dir(kind: str) -> Path:
    """``robots`` or ``configs``: inside the wheel, else the source tree's top level."""
    package = Path(__file__).resolve().parents[1]  # excit_cli/
    packaged = package / "_data" / kind
    return packaged if packaged.is_dir() else package.parent / kind


@dataclass(frozen=True)
class RobotEntry:
    """A robot ``--robot NAME`` can name.

    Attributes:
        name: the robot's name.
        source: where its URDF comes from ('shipped' or the package name).
        urdf: its URDF path, or None if the package is not installed.
        body_config: its body-model limits file, if one is shipped.
    """

    name: str
    source: str
    urdf: Path | None
    body_config: Path | None


def _package_share(package: str) -> Path | None:
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix" / "share" / package
        if candidate.is_dir():
            return candidate
    return None


def _entry(name: str) -> RobotEntry | None:
    robots, configs = data_dir("robots"), data_dir("configs")
    config = configs / f"{name}_body.yaml"
    body = config if config.is_file() else None
    shipped = robots / f"{name}.urdf"
    if shipped.is_file():
        return RobotEntry(name, "shipped", shipped, body)
    ref = robots / f"{name}.ref.yaml"
    if not ref.is_file():
        return None
    data = read_yaml(ref)
    if not isinstance(data, dict) or not {"package", "path"} <= set(data):
        raise ConfigError(ref, "a robot reference needs the keys 'package' and 'path'")
    share = _package_share(str(data["package"]))
    urdf = share / str(data["path"]) if share is not None else None
    return RobotEntry(name, str(data["package"]), urdf, body)


def robot_names() -> list[str]:
    robots = data_dir("robots")
    names = {p.stem for p in robots.glob("*.urdf")}
    names |= {p.name[: -len(".ref.yaml")] for p in robots.glob("*.ref.yaml")}
    return sorted(names)


def list_robots() -> list[RobotEntry]:
    return [e for e in (_entry(n) for n in robot_names()) if e is not None]


def find_robot(name: str) -> RobotEntry:
    """The robot called ``name``.

    Raises:
        UnknownChoiceError: no such robot (the message lists the shipped ones).
        MissingPackageError: the robot's package is not installed.
    """
    entry = _entry(name)
    if entry is None:
        raise UnknownChoiceError("robot", name, robot_names())
    if entry.urdf is None or not entry.urdf.is_file():
        raise MissingPackageError(
            entry.source,
            f"robot '{name}' comes from the package '{entry.source}', which is not installed; "
            f"pip install {entry.source}, or pass --urdf",
        )
    return entry
