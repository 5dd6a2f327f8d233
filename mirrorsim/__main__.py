"""``python -m mirrorsim ...``: the ``mirrorsim`` command, for where its script is not on PATH."""

import sys

from mirrorsim.application.cli import main

sys.exit(main())
