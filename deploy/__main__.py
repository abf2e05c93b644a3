"""``python -m deploy`` is ``auh-deploy``."""

from deploy.cli import main

if __name__ == "__main__":  # not when a tool merely imports every module
    raise SystemExit(main())
