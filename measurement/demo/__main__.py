"""`python -m measurement.demo`: the command of `measurement.demo.cli`."""

from measurement.demo.cli import main

raise SystemExit(main())
