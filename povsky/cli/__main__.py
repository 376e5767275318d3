"""``python -m povsky.cli``: the ``povsky`` command."""

from povsky.cli import main

main()
