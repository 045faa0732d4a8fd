import sys

from collision.cli import main

sys.exit(main())
