"""``python -m controller_b1`` is ``auh-b1``."""

from controller_b1.main import main

raise SystemExit(main())
