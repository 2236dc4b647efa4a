"""Comparing computed values across machines (the rule every test follows).

Values that pass through BLAS/LAPACK (least-squares fits, ``lstsq``, ``polyfit``) or libm
(``sin``, ``exp``, ``log``) differ between CPUs and numpy kernels (AVX2 against AVX-512, an
X86_V3 against an X86_V4 build) in the last bits: about 1e-15 relative. So:

* a value compared with a **fixture made on another machine** (the shipped sample bag's live
  analysis, any file in ``bags/``) is compared with :func:`assert_close_tree`, relative
  tolerance ``CROSS_MACHINE_RTOL`` = 1e-9: a million times the rounding differences seen
  between kernels, and far below any change the extraction could make on purpose (a changed
  estimator, window or regime rule moves the points by 1e-4 or more);
* bit-for-bit equality stays only where both sides run **on the same machine in the same
  test** (ROS lock-step against headless, a bag replay against the live analysis of the run
  that recorded it, the same scene twice).
"""

from __future__ import annotations

import math
from typing import Any

CROSS_MACHINE_RTOL = 1e-9
CROSS_MACHINE_ATOL = 1e-12
"""Absolute floor for values that are zero in exact arithmetic (a residual, an offset)."""


def assert_close_tree(actual: Any, expected: Any, path: str = "$") -> None:
    """Equal structure and strings; floats within the cross-machine tolerance."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict), f"{path}: {actual!r} is not a mapping"
        assert sorted(actual) == sorted(expected), f"{path}: keys differ"
        for key in expected:
            assert_close_tree(actual[key], expected[key], f"{path}.{key}")
    elif isinstance(expected, list):
        assert isinstance(actual, list), f"{path}: {actual!r} is not a list"
        assert len(actual) == len(expected), f"{path}: {len(actual)} != {len(expected)} items"
        for i, (a, e) in enumerate(zip(actual, expected, strict=True)):
            assert_close_tree(a, e, f"{path}[{i}]")
    elif isinstance(expected, float) and not isinstance(actual, bool):
        assert isinstance(actual, int | float), f"{path}: {actual!r} is not a number"
        assert math.isclose(
            actual, expected, rel_tol=CROSS_MACHINE_RTOL, abs_tol=CROSS_MACHINE_ATOL
        ), f"{path}: {actual!r} != {expected!r} (rtol {CROSS_MACHINE_RTOL})"
    else:
        assert actual == expected, f"{path}: {actual!r} != {expected!r}"
