from sim.plant.cli import main

raise SystemExit(main())
