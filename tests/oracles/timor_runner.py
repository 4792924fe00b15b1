"""Calling timor-python from the tests: `tests/oracles/timor_oracle.py` run in
`.venv-timor` (JSON in, JSON out)."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).resolve().parent / "timor_oracle.py"


def timor_python() -> Path:
    """The interpreter of the virtual environment that has timor-python (pin<3)."""
    path = Path(os.environ.get("ARMSYNTH_TIMOR_PYTHON", ROOT / ".venv-timor" / "bin" / "python"))
    if not path.exists():
        pytest.fail(f"no timor-python environment at {path}: ./scripts/test.sh makes it")
    return path


def run_timor(request: dict[str, Any], timeout_s: float = 600) -> Any:
    """What timor-python answers to ``request`` (see timor_oracle.py)."""
    done = subprocess.run(
        [str(timor_python()), str(SCRIPT)],
        input=json.dumps(request),
        capture_output=True,
        text=True,
        timeout=timeout_s,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    return json.loads(done.stdout)
