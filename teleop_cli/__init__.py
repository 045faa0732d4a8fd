"""What every command of the project shares about how it ends: its output to a reader that may
have gone (`output`) and SIGINT/SIGTERM (`signals`)."""
