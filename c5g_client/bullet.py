"""pybullet, imported once for every user of it (the robot stand-ins, the collision world) with
the build-time banner it prints from C on import kept off the terminal (`c_stderr_silenced`)."""

from c5g_client.quiet import c_stderr_silenced

with c_stderr_silenced():
    import pybullet

__all__ = ["pybullet"]
