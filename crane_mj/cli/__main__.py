"""``python -m crane_mj.cli``: the same as the ``crane-mj`` command."""

from crane_mj.cli import main

raise SystemExit(main())
