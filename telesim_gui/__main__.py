from telesim_gui.cli import main

raise SystemExit(main())
