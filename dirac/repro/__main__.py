"""``python -m dirac.repro``: run the figure notebooks (:mod:`dirac.repro.figures`)."""

import sys

from .figures import main

sys.exit(main())
