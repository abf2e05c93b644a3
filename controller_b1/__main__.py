"""``python -m controller_b1`` is ``auh-b1``."""

from controller_b1.main import main

if __name__ == "__main__":  # not when a tool merely imports every module
    raise SystemExit(main())
