"""The singular bands of the Comau mapping (SPEC 4): where a direction has no azimuth to speak of,
the joint that would turn with it holds.

- **Shoulder**: while the reach `v = hand - neck` is within the band of the vertical (`rho <
  |v| sin(band)`), joint 1 keeps its value: the reach's azimuth is undefined there, and a hand
  that passes over (or under) the neck would swing joint 1 through up to 180°.
- **Wrist**: while the hand, in the robot's forearm frame, is within the band of the forearm axis,
  joint 4 keeps its value (`teleop_server.comau.wrist`).

Inside a band the arm error can reach twice the band; elsewhere the mapping's is 0 up to the
limits.
"""

DEFAULT_SHOULDER_BAND_DEG = 10.0
"""Within 10° of the vertical a tracker's reach (its hand a few centimetres off the neck's
vertical, a few millimetres of noise) gives an azimuth that swings with the noise."""
MAX_SHOULDER_BAND_DEG = 45.0
"""A wider band would hold joint 1 through deliberate raises of the arm."""
DEFAULT_WRIST_BAND_DEG = 10.0
"""Within 10° of a straight wrist a tracker's hand direction (a few centimetres of
wrist-to-fingertip, a few millimetres of noise) gives no azimuth to speak of."""
MAX_WRIST_BAND_DEG = 45.0
"""A wider band would hold joint 4 through deliberate bends of the hand."""
