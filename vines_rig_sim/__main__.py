"""``python -m vines_rig_sim``: the same as ``vines-plant`` (accepts ``--ros-args ...``)."""

import sys

from vines_rig_sim.node import main

sys.exit(main())
