"""`python -m nao_client`: the same as `nao-client`."""

from nao_client.cli import main

raise SystemExit(main())
