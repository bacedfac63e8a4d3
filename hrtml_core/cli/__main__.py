"""``python -m hrtml_core.cli``: the same as the ``hrtml`` console script."""

from hrtml_core.cli import main

main()
