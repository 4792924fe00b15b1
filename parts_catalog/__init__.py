"""Part data files: one directory per shipped catalog (``hebi-x``, ``tiny``)."""

from pathlib import Path

CATALOGS_DIR = Path(__file__).resolve().parent
