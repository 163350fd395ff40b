"""``python -m acg_core.cli`` runs the ``acg`` command."""

from acg_core.cli import main

main()
