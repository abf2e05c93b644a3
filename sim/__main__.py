"""``python -m sim`` is ``auh-sil``."""

from sim.sil import main

if __name__ == "__main__":  # not when a tool merely imports every module
    raise SystemExit(main())
