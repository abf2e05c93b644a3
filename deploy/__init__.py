"""The cross-deploy tool (``auh-deploy``) beside what it deploys: the systemd units
(``deploy/systemd``), the example board configs (``deploy/config``) and the board-side install
recipe (``deploy/auh-install``). Host only: the boards' wheel never carries this package.

One module per job: :mod:`deploy.wheel` (the boards' wheel), :mod:`deploy.stage` (the tree a board
gets), :mod:`deploy.push` (push and rollback over ssh), :mod:`deploy.keys` (the CURVE key pairs),
:mod:`deploy.cli` (the ``auh-deploy`` command line); :mod:`deploy.rootfs` builds the Debian
userlands the emulated checks run the boards in (armhf for B1, arm64 for B2).

This file imports nothing, so ``python3 -m deploy.rootfs`` runs with a bare ``python3`` in
the source tree, before this project is installed.
"""

BOARDS = ("b1", "b2")


class DeployError(RuntimeError):
    """A stage or push that cannot go on; the message says what and where."""
