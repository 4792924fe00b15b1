"""timor-python offline, for the programs run in its environment (``.venv-timor``): call
`offline` before Timor is imported.

HOME becomes a directory of its own whose ``cobra.config`` points CoBRA's API at a
closed loopback port and whose ``timor.config`` points at the schema files beside this
module (``schemata/``: armsynth's renderings of CoBRA's schemas, which its website
serves); CoBRA's listing of further module sets is asked of its local cache only, which
is empty. Nothing reaches the network.
"""

from __future__ import annotations

import functools
import importlib
import os
import tempfile
from pathlib import Path

SCHEMATA = Path(__file__).resolve().parent / "schemata"


def offline() -> Path:
    """Set timor-python up to run offline; the HOME made for it."""
    home = Path(tempfile.mkdtemp(prefix="timor-home-"))
    (home / ".config").mkdir()
    (home / "cobra_cache" / "module_dbs" / "2022").mkdir(parents=True)  # none cached
    (home / ".config" / "cobra.config").write_text(
        "[LOGGING]\nfilemode = a\nlevel = WARNING\n"
        f"filename = {home / 'cobra.log'}\n"
        f"[FILE_LOCATIONS]\ncache = {home / 'cobra_cache'}\n"
        "[API]\nbase_url = http://127.0.0.1:9/api/\nversion = 2022\n"
    )
    (home / ".config" / "timor.config").write_text(f"[FILE_LOCATIONS]\nschema_dir = {SCHEMATA}\n")
    os.environ["HOME"] = str(home)
    cobra_robots = importlib.import_module("cobra.robot.robot")
    listing = getattr(cobra_robots, "get_available_module_dbs")  # noqa: B009 (not typed)
    # (timor imports it from there)
    setattr(cobra_robots, "get_available_module_dbs", functools.partial(listing, locally=True))  # noqa: B010
    return home
