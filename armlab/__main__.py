"""``python -m armlab`` is the ``armlab`` command."""

import sys

from armlab.cli import main

sys.exit(main())
