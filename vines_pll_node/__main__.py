"""``python -m vines_pll_node``: the same as ``vines-pll`` (accepts ``--ros-args ...``)."""

import sys

from vines_pll_node.node import main

sys.exit(main())
