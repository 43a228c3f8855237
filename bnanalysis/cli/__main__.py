"""``python -m bnanalysis.cli``: the same as the ``bnrobot`` console script."""

import sys

from bnanalysis.cli import main

sys.exit(main())
