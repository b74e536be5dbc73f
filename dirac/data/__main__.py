"""``python -m dirac.data fetch [NAME ...]``, see :func:`dirac.data.main`."""
import sys

from . import main

sys.exit(main())
