"""``python -m avoider_b2`` is ``auh-b2``."""

from avoider_b2.service import main

raise SystemExit(main())
