"""``python -m visual``: `teleop-render`."""

import sys

from visual.render_cli import main

sys.exit(main())
