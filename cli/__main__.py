"""`python -m pathlife.cli ...` runs the `pathlife` command."""

import sys

from .entry import main

sys.exit(main())
