"""Visual outputs of a run: a rendered video, a live browser view, MCAP for the ROS 2 tools.

Everything here runs in its own process, after a run or beside it, never in the client's loop.

Exceptions::

    VisualError                 (visual.errors)
     ├── RunFilesError          a run folder's file is missing or unreadable
     └── ViewError              the live view cannot start (port in use, bad address)
"""
