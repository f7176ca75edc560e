"""``python -m rlnav_edu`` runs the ``rlnav-edu`` command line."""

from rlnav_edu.cli import main

raise SystemExit(main())
