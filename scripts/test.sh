#!/usr/bin/env bash
# Set up the virtual environments with the pinned versions and the tools the tests use as
# oracles, then lint, type-check and test.
set -euo pipefail
cd "$(dirname "$0")/.."
# urdfdom's check_urdf (Debian liburdfdom-tools) reads every package's URDF; the queue
# tests run on PostgreSQL 15 too (started by the tests in a temporary directory), and
# the many-host test needs iproute2 (ip netns) and procps (pgrep)
missing=()
command -v check_urdf >/dev/null 2>&1 || missing+=(liburdfdom-tools)
ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || missing+=(postgresql-15)
command -v ip >/dev/null 2>&1 || missing+=(iproute2)
command -v pgrep >/dev/null 2>&1 || missing+=(procps)
# the web app's tests drive Debian's Chromium headless (Playwright, executable_path)
[ -x /usr/bin/chromium ] || missing+=(chromium)
# every example's package is built and tested by Debian's colcon and ament_cmake, and
# found by ament_index_python
command -v colcon >/dev/null 2>&1 || missing+=(colcon)
ros=(python3-colcon-ros python3-colcon-cmake python3-colcon-test-result ament-cmake
    python3-ament-index)
dpkg -s "${ros[@]}" >/dev/null 2>&1 || missing+=("${ros[@]}")
if [ ${#missing[@]} -gt 0 ]; then
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"
fi
# the oracles' environments install while the main one installs and the code is checked
# (pip waits on the network and the disk more than on a core); the tests wait for them
oracles_log=$(mktemp)
(
    # HEBI's SDK pins numpy<2: it gets an environment of its own, driven through files
    python3 -m venv .venv-hebi
    .venv-hebi/bin/python -m pip install -q -c tests/oracles/hebi-constraints.txt hebi-py
    # timor-python pins Pinocchio below 3: an environment of its own too, driven by JSON
    # (its genetic algorithm imports tqdm, which it does not declare)
    python3 -m venv .venv-timor
    .venv-timor/bin/python -m pip install -q -c tests/oracles/timor-constraints.txt \
        timor-python tqdm
) >"$oracles_log" 2>&1 &
oracles=$!
python3 -m venv .venv
.venv/bin/python -m pip install -q -c constraints.txt -e '.[dev]'
.venv/bin/ruff check .
.venv/bin/mypy
if ! wait "$oracles"; then
    cat "$oracles_log" >&2
    echo "error: the oracles' environments (.venv-hebi, .venv-timor) did not install" >&2
    exit 1
fi
rm -f "$oracles_log"
if [ $# -gt 0 ]; then
    exec .venv/bin/python -m pytest "$@"
fi
# the suite on both cores, then the tests that bound a wall-clock latency, alone (both
# phases run, and either failing fails the command)
status=0
.venv/bin/python -m pytest -n 2 --dist loadgroup -m "not serial" || status=$?
.venv/bin/python -m pytest -m serial || status=$?
exit "$status"
