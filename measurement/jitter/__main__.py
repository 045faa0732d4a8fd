"""`python -m measurement.jitter`: the command of `measurement.jitter.cli`."""

from measurement.jitter.cli import main

raise SystemExit(main())
