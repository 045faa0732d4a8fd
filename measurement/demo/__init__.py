"""`teleop-demo`: the server and a robot's client as two real processes, then the run's figures.

- `cli`: the command (`main`), its flags (`config`) and what differs by robot (`robots`);
- `pair`: the processes of a run (server, client, collision monitor) and their logs;
- `run_summary`, `run_plots`: a run's numbers, its table and ``summary.json``, its plots;
- `operator_reference`, `ik_run`: the operator's own joints or targets behind the lag and the
  arm error (joints mode), the flange's following (ik mode);
- `nao_run`: the NAO's figures (imitation lag, walk); `camera_run`: a camera's or video's run.
"""
