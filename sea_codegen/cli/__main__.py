"""``python -m sea_codegen.cli``."""

from sea_codegen.cli import run

run()
