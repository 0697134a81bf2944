from gridisc.cli import main

raise SystemExit(main())
