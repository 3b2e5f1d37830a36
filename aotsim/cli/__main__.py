"""``python -m aotsim.cli``: the ``aotsim`` command."""

from aotsim.cli import main

main()
