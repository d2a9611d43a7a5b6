"""Allow ``python -m ssto_cli``."""

from ssto_cli.cli import main

main()
