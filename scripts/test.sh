#!/usr/bin/env bash
# The whole test suite: lint, import contracts, mypy, then pytest under a hard timeout, with Fast DDS shared
# memory cleaned before and after so that no run inherits or leaves stale segments.
set -uo pipefail
cd "$(dirname "$0")/.."
VENV=.venv
# the DDS environment (loopback-only profile) is set by every vines process and by tests/conftest.py
# no ROS_DOMAIN_ID: every test and `vines run` reserves its own (vines_ros.domain)
export MPLBACKEND=Agg
export PYTHONFAULTHANDLER=1

clean_shm() {
  "$VENV/bin/python" -c "from vines_ros.shm import clean_dead_shared_memory as c; c()"
}
clean_shm
"$VENV/bin/ruff" check . || exit 1
"$VENV/bin/lint-imports" --no-cache >/dev/null || { "$VENV/bin/lint-imports" --no-cache; exit 1; }
echo "import contracts: kept (.importlinter)"
"$VENV/bin/mypy" || exit 1
timeout --signal=TERM --kill-after=30 900 "$VENV/bin/python" -m pytest -p no:cacheprovider "$@"
rc=$?
clean_shm
left=$(ls /dev/shm | grep -c '^fastrtps_' || true)
[ "$left" = 0 ] || echo "warning: $left Fast DDS files still in /dev/shm (live processes?)" >&2
exit $rc
