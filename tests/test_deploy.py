"""The container files read against the code they run (no Docker engine here): every
command they give parses with the `armsynth` command line, every ``ARMSYNTH_*`` they set
is a setting, and the image copies every package the wheel installs."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path
from typing import Any

import pytest
import yaml

from service.cli import build_parser
from service.settings import PREFIX, Settings, load_settings
from tests.helpers import ROOT

COMPOSE: dict[str, Any] = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
DOCKERFILE = (ROOT / "Dockerfile").read_text()


def _armsynth_commands() -> list[list[str]]:
    commands = [s["command"] for s in COMPOSE["services"].values() if "command" in s]
    commands.append(json.loads(re.findall(r"^CMD (\[.*\])$", DOCKERFILE, re.M)[-1]))
    return [c[1:] for c in commands if c[0] == "armsynth"]


@pytest.mark.parametrize("argv", _armsynth_commands(), ids=" ".join)
def test_every_container_command_parses(argv: list[str]) -> None:
    """compose's and the image's commands are commands of this `armsynth`."""
    assert callable(build_parser().parse_args(argv).func)


def test_every_variable_the_containers_set_is_a_valid_setting() -> None:
    """Each ARMSYNTH_* of compose and the Dockerfile names a setting, and the values
    compose gives pass its validation (the database URL among them)."""
    given: dict[str, str] = {}
    for service in COMPOSE["services"].values():
        environment = service.get("environment", {}).items()
        given |= {k: str(v) for k, v in environment if k.startswith(PREFIX)}
    given |= dict(re.findall(r"(ARMSYNTH_\w+)=(\S+)", DOCKERFILE))
    names = {k.removeprefix(PREFIX).lower() for k in given}
    assert names <= set(Settings.model_fields)
    settings = load_settings(**{k.removeprefix(PREFIX).lower(): v for k, v in given.items()})
    assert settings.database().startswith("postgresql+psycopg://armsynth:armsynth@db:5432/")


def test_the_image_copies_every_package_the_wheel_installs() -> None:
    """The Dockerfile's COPY lines cover pyproject's packages (core, jobs, service, ...)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    packages = {p.rstrip("*") for p in project["tool"]["setuptools"]["packages"]["find"]["include"]}
    copied = set(re.findall(r"^COPY (\w+) \./\1$", DOCKERFILE, re.M))
    assert packages <= copied


@pytest.mark.slow
def test_the_wheel_carries_the_web_app_the_examples_and_the_migrations(tmp_path: Path) -> None:
    """`pip install` then `armsynth serve` is all a user runs: the wheel holds every file
    of service/web (the vendored libraries too), the example tasks and the migrations."""
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(tmp_path), str(ROOT)],
        check=True, capture_output=True, timeout=300,
    )  # fmt: skip
    (wheel,) = tmp_path.glob("armsynth-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    wanted = [p for p in (ROOT / "service" / "web").rglob("*") if p.is_file()]
    wanted += [*(ROOT / "examples").glob("*.json"), *(ROOT / "jobs" / "migrations").rglob("*.py")]
    files = sorted(p.relative_to(ROOT).as_posix() for p in wanted)
    assert [f for f in files if f not in names] == []
