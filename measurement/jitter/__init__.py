"""`c5g-jitter`: the deadline jitter of the ways to run a periodic loop, one after the other.

- `cli`: the command (`main`) and its flags (`config`);
- `rows`: one row per way of running the loop, and their table;
- `client`: the row of the real ``c5g-client`` against a real server;
- `load`: the background load of a run under stress.
"""
