"""``python -m tfgyro.cli``: the `tfgyro` command."""

import sys

from . import main

sys.exit(main())
