"""``python -m cuelearn``: the ``cuelearn`` command."""

import sys

from cuelearn.cli.main import main

sys.exit(main())
