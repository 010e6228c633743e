"""``python -m biped``: the same as the ``biped`` command."""

import sys

from biped.cli import main

sys.exit(main())
