"""Calling HEBI's SDK from the tests: `tests/oracles/hebi_sdk.py` run in `.venv-hebi`."""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = Path(__file__).resolve().parent / "hebi_sdk.py"


def hebi_python() -> Path:
    """The interpreter of the virtual environment that has hebi-py (numpy<2)."""
    path = Path(os.environ.get("ARMSYNTH_HEBI_PYTHON", ROOT / ".venv-hebi" / "bin" / "python"))
    if not path.exists():
        pytest.fail(f"no hebi-py environment at {path}: ./scripts/test.sh makes it")
    return path


def run_hebi(models: list[dict[str, Any]]) -> dict[str, Any]:
    """What HEBI's SDK computes for each ``{"hrdf", "q", "gravity"}`` (see hebi_sdk.py)."""
    with tempfile.TemporaryDirectory() as tmp:
        request, result = Path(tmp) / "request.json", Path(tmp) / "result.json"
        request.write_text(json.dumps({"models": models}), encoding="utf-8")
        done = subprocess.run(
            [str(hebi_python()), str(SCRIPT), str(request), str(result)],
            capture_output=True,
            text=True,
            timeout=300,
            check=False,
        )
        assert done.returncode == 0, done.stderr
        out: dict[str, Any] = json.loads(result.read_text(encoding="utf-8"))
        return out
