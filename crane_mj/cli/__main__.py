from crane_mj.cli import main

raise SystemExit(main())
