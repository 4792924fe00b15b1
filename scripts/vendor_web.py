"""Vendor the web app's front-end dependencies into ``service/web/vendor``.

    python scripts/vendor_web.py

Installs exactly what ``frontend/package-lock.json`` pins (``npm ci``, no install
scripts), then copies the ES modules the app imports and every module they import in
turn, each package's licence, and a manifest (``vendor/MANIFEST.json``: versions and
SHA-256 of every file, which the tests check). Bare specifiers (``'three'``,
``'three/examples/jsm/…'``) are rewritten to relative paths, so the browser needs no
import map and the pages need no inline script (the server's CSP forbids them).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FRONTEND = ROOT / "frontend"
VENDOR = ROOT / "service" / "web" / "vendor"

# what the app imports (package, path in the package)
ENTRIES = [
    ("three", "build/three.module.js"),
    ("three", "examples/jsm/controls/OrbitControls.js"),
    ("three", "examples/jsm/loaders/STLLoader.js"),
    ("urdf-loader", "src/URDFLoader.js"),
    ("uplot", "dist/uPlot.esm.js"),
    ("@cfworker/json-schema", "dist/esm/index.js"),
]
# copied as they are: a stylesheet, Swagger UI's bundle (a classic script, for /docs) and
# ReDoc's standalone bundle (for /redoc; its React and styled-components are inside)
ASSETS = [
    ("uplot", "dist/uPlot.min.css"),
    ("swagger-ui-dist", "swagger-ui-bundle.js"),
    ("swagger-ui-dist", "swagger-ui.css"),
    ("swagger-ui-dist", "NOTICE"),  # (the Apache licence asks that it travel with it)
    ("redoc", "bundles/redoc.standalone.js"),
    ("redoc", "bundles/redoc.standalone.js.LICENSE.txt"),  # its bundled packages' notices
]
# ReDoc's sidebar shows Redocly's logo from its CDN: the vendored bundle draws an empty
# inline SVG instead (nothing is fetched from elsewhere; the "API docs by Redocly" link stays)
PATCHES = {
    ("redoc", "bundles/redoc.standalone.js"): (
        (
            b"https://cdn.redoc.ly/redoc/logo-mini.svg",
            b"data:image/svg+xml,%3Csvg xmlns='http://www.w3.org/2000/svg'/%3E",
        ),
    ),
}
LICENCES = {  # urdf-loader ships none: see below
    "three": "LICENSE",
    "uplot": "LICENSE",
    "swagger-ui-dist": "LICENSE",
    "redoc": "LICENSE",
}
BARE = {"three": ("three", "build/three.module.js")}
IMPORT = re.compile(r"""((?:import|export)\s[^'"]*?\sfrom\s*|import\s*)(['"])([^'"]+)\2""")


def resolve(package: str, path: str, specifier: str) -> tuple[str, str]:
    """The (package, path) a specifier in ``package/path`` names."""
    if specifier.startswith("."):
        target = os.path.normpath(os.path.join(os.path.dirname(path), specifier))
        return package, target
    if specifier in BARE:
        return BARE[specifier]
    name, _, rest = specifier.partition("/")
    if name == "three" and rest.startswith("addons/"):  # three's exports map
        return name, "examples/jsm/" + rest.removeprefix("addons/")
    if name in {p for p, _ in ENTRIES} and rest:
        return name, rest
    raise SystemExit(f"{package}/{path}: cannot vendor the import {specifier!r}")


def vendor(modules: Path) -> dict[str, str]:
    """Copy the import closure of `ENTRIES` from ``modules`` (node_modules) to `VENDOR`;
    the SHA-256 of each file written, by its path under `VENDOR`."""
    shutil.rmtree(VENDOR, ignore_errors=True)
    written: dict[str, str] = {}
    pending = list(ENTRIES)
    seen: set[tuple[str, str]] = set()
    while pending:
        package, path = pending.pop()
        if (package, path) in seen:
            continue
        seen.add((package, path))
        source = (modules / package / path).read_text(encoding="utf-8")

        def rewrite(m: re.Match[str], package: str = package, path: str = path) -> str:
            target = resolve(package, path, m.group(3))
            pending.append(target)
            here = Path(package, path).parent
            relative = os.path.relpath(Path(*target), here)
            relative = relative if relative.startswith(".") else f"./{relative}"
            return f"{m.group(1)}{m.group(2)}{relative}{m.group(2)}"

        _write(Path(package, path), IMPORT.sub(rewrite, source).encode(), written)
    for package, path in ASSETS:
        data = (modules / package / path).read_bytes()
        for old, new in PATCHES.get((package, path), ()):
            if old not in data:
                raise SystemExit(f"{package}/{path}: {old!r} is gone: check the patch")
            data = data.replace(old, new)
        _write(Path(package, path), data, written)
    for package, name in LICENCES.items():
        _write(Path(package, "LICENSE"), (modules / package / name).read_bytes(), written)
    _write(Path("urdf-loader", "LICENSE"), _urdf_loader_licence(modules), written)
    _write(Path("@cfworker/json-schema", "LICENSE"), _cfworker_licence(modules), written)
    return written


APACHE_2 = Path("/usr/share/common-licenses/Apache-2.0")  # Debian's copy of the text


def _declared(
    modules: Path, package: str, licence: str, author_if_unnamed: str = ""
) -> tuple[str, str]:
    """The version and author of a package whose npm tarball ships no licence file, from
    its package.json, which must still name ``licence``."""
    meta = json.loads((modules / package / "package.json").read_text())
    if meta["license"] != licence:
        raise SystemExit(f"{package}'s licence is now {meta['license']}: check it")
    author = meta.get("author", author_if_unnamed)
    return meta["version"], author.get("name", "") if isinstance(author, dict) else author


def _urdf_loader_licence(modules: Path) -> bytes:
    """urdf-loader names Apache-2.0: its text (Debian's copy) after a line naming it."""
    version, author = _declared(modules, "urdf-loader", "Apache-2.0", "Garrett Johnson")
    head = f"urdf-loader {version} by {author}, licensed under the Apache License 2.0:\n\n"
    return head.encode() + APACHE_2.read_bytes()


MIT = """Permission is hereby granted, free of charge, to any person obtaining a copy of
this software and associated documentation files (the "Software"), to deal in the
Software without restriction, including without limitation the rights to use, copy,
modify, merge, publish, distribute, sublicense, and/or sell copies of the Software, and
to permit persons to whom the Software is furnished to do so, subject to the following
conditions:

The above copyright notice and this permission notice shall be included in all copies
or substantial portions of the Software.

THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR IMPLIED,
INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY, FITNESS FOR A
PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE AUTHORS OR COPYRIGHT
HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER LIABILITY, WHETHER IN AN ACTION OF
CONTRACT, TORT OR OTHERWISE, ARISING FROM, OUT OF OR IN CONNECTION WITH THE SOFTWARE OR
THE USE OR OTHER DEALINGS IN THE SOFTWARE.
"""


def _cfworker_licence(modules: Path) -> bytes:
    """@cfworker/json-schema names MIT: its text after a line naming it and its author."""
    version, author = _declared(modules, "@cfworker/json-schema", "MIT")
    head = f"@cfworker/json-schema {version}: MIT License\n\nCopyright (c) {author}\n\n"
    return head.encode() + MIT.encode()


def _write(relative: Path, data: bytes, written: dict[str, str]) -> None:
    target = VENDOR / relative
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(data)
    written[relative.as_posix()] = hashlib.sha256(data).hexdigest()


def versions(modules: Path) -> dict[str, str]:
    return {
        p: json.loads((modules / p / "package.json").read_text())["version"]
        for p in sorted({p for p, _ in ENTRIES} | {p for p, _ in ASSETS})
    }


def main() -> int:
    subprocess.run(
        ["npm", "ci", "--ignore-scripts", "--no-audit", "--no-fund"], cwd=FRONTEND, check=True
    )
    modules = FRONTEND / "node_modules"
    files = vendor(modules)
    manifest = {"versions": versions(modules), "files": dict(sorted(files.items()))}
    (VENDOR / "MANIFEST.json").write_text(json.dumps(manifest, indent=1) + "\n")
    print(f"vendored {len(files)} files into {VENDOR.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
