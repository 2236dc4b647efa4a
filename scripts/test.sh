#!/usr/bin/env bash
# The whole test suite: lint, then pytest under a hard timeout, with Fast DDS shared
# memory cleaned before and after so that no run inherits or leaves stale segments.
set -uo pipefail
cd "$(dirname "$0")/.."
VENV=.venv
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export FASTRTPS_DEFAULT_PROFILES_FILE="$PWD/vines_msgs_py/fastdds_profile.xml"
export ROS_DOMAIN_ID=$(( (RANDOM % 90) + 1 ))
export MPLBACKEND=Agg
export PYTHONFAULTHANDLER=1

"$VENV/bin/fastdds" shm clean >/dev/null 2>&1 || true
"$VENV/bin/ruff" check . || exit 1
timeout --signal=TERM --kill-after=30 900 "$VENV/bin/python" -m pytest -p no:cacheprovider "$@"
rc=$?
"$VENV/bin/fastdds" shm clean >/dev/null 2>&1 || true
exit $rc
