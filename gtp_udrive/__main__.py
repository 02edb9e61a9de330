from gtp_udrive.cli import main

raise SystemExit(main())
