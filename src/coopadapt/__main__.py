"""``python -m coopadapt``: the command line."""

from coopadapt.cli import main

main()
