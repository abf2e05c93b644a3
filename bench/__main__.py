"""``python -m bench`` is ``auh-bench``."""

from bench.cli import main

if __name__ == "__main__":  # not when a tool merely imports every module
    raise SystemExit(main())
