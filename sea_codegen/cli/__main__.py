"""``python -m sea_codegen.cli``."""

import sys

from sea_codegen.cli import main

sys.exit(main())
