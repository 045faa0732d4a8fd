"""`python -m c5g_client`: the same as the `c5g-client` command."""

from c5g_client.cli import main

raise SystemExit(main())
