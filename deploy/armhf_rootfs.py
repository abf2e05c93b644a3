"""B1's Debian bookworm armhf userland: ``deploy.rootfs`` for ``--arch armhf``, under its old name.

``python3 deploy/armhf_rootfs.py ROOT ...`` and ``python3 -m deploy.armhf_rootfs ROOT ...`` take
the options of :mod:`deploy.rootfs` and build the armhf userland, with a bare ``python3`` too.
"""

import sys
from pathlib import Path

if not __package__:
    # Run by path: the directory on sys.path is deploy/ itself, not the tree that holds it.
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from deploy.rootfs import ARMHF, main

if __name__ == "__main__":
    sys.exit(main(["--arch", ARMHF.debian, *sys.argv[1:]]))
