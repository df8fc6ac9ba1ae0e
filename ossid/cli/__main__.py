"""``python -m ossid.cli``."""

import sys

from ossid.cli.main import main

sys.exit(main())
