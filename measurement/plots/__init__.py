"""The PNG figures of the measurement tools (matplotlib, no display needed).

- `figures`: a run's motion (joints, cartesian path, override, walk) and the interpolator study;
- `timing`: a run's timing (wake-up latency, execution parts, end-to-end latency).
"""
