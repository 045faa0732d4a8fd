"""The measurement tools: three commands over a shared analysis and plotting layer.

The map, a folder a part::

    measurement/
    ├── demo/       teleop-demo: the server and a robot's client as two processes, then the
    │               run's numbers (latency, lag, arm error), plots, MCAP file and video
    ├── jitter/     c5g-jitter: the deadline jitter of the ways to run a periodic loop
    ├── study/      c5g-compare-interpolators: recorded target streams through the server's
    │               filters and the client's interpolators, and the wrist's plot of the docs
    ├── analysis/   the figures every command computes: percentiles, latency, tracking and lag,
    │               the arm error, what a robot could follow, steal time
    ├── plots/      the PNG figures (matplotlib): motion, interpolators, timing
    ├── processes.py    child processes: start, wait for a port, stop
    ├── command_line.py a command's configuration model parsed (--config, --print-config)
    └── errors.py       the error root, `MeasurementError`

The layers: `demo`, `jitter` and `study` import `analysis`, `plots` and the three modules at the
top; `analysis` and `plots` never import a command (`tests/test_import_layers.py`).
"""
