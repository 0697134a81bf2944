from gridisc.cli.main import main

raise SystemExit(main())
