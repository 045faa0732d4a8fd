"""`python -m teleop_faults`: the same as the `teleop-faults` command."""

from teleop_faults.cli import main

raise SystemExit(main())
