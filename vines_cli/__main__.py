import sys

from vines_cli.main import main

sys.exit(main())
