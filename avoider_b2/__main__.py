"""``python -m avoider_b2`` is ``auh-b2``."""

from avoider_b2.main import main

if __name__ == "__main__":  # not when a tool merely imports every module
    raise SystemExit(main())
