"""``python -m acg_core.cli`` runs the ``acg`` command."""

from acg_core.cli.app import main

main()
