"""The cross-deploy tool (``auh-deploy``) beside what it deploys: the systemd units
(``deploy/systemd``), the example board configs (``deploy/config``) and the board-side install
recipe (``deploy/auh-install``). Host only: the boards' wheel never carries this package."""
