"""``python -m vines_decay_analyzer``: the analyzer node process (recorder + live analysis)."""

import sys

from vines_decay_analyzer.node import main

sys.exit(main())
