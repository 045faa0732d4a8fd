"""`python -m teleop_server`: the `teleop-server` command."""

from teleop_server.cli import main

raise SystemExit(main())
