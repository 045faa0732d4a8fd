"""`python -m measurement.study`: the command of `measurement.study.cli`."""

from measurement.study.cli import main

raise SystemExit(main())
