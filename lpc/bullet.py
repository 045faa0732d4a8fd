"""pybullet, imported once for every user of it (the robot stand-ins, the collision world) with
the build-time banner it prints from C on import kept off the terminal (`c_stderr_silenced`)."""

from typing import Self

from lpc.quiet import c_stderr_silenced

with c_stderr_silenced():
    import pybullet

__all__ = ["PhysicsClientOwner", "pybullet"]


class PhysicsClientOwner:
    """Owns one pybullet physics client, ``_client`` (-1 when there is none): `close()`
    disconnects it (calling it again does nothing), and so does the end of a ``with`` block."""

    _client: int = -1

    @property
    def client_id(self) -> int:
        """The pybullet physics client (-1 once closed)."""
        return self._client

    def close(self) -> None:
        """Disconnect the physics client; calling it again does nothing."""
        if self._client >= 0:
            client, self._client = self._client, -1
            pybullet.disconnect(physicsClientId=client)

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
