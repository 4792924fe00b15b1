"""``python -m service.cli``: the ``armsynth`` command."""

import sys

from service.cli import main

sys.exit(main())
