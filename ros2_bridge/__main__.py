import sys

from ros2_bridge.cli import main

sys.exit(main())
