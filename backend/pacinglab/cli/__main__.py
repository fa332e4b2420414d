"""`python -m pacinglab.cli`."""

import sys

from pacinglab.cli import main

sys.exit(main())
