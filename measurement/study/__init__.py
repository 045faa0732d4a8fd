"""`c5g-compare-interpolators`: recorded target streams through the server's filters and the
client's interpolators, row by row.

- `cli`: the command (`main`); `config`: its flags and `--config` file (`StudyConfig`);
- `target_stream`: what the server would send of a source;
- `rows`: one interpolator's run over a stream and its figures; `table`: the printed table;
- `wrist_plot`: the wrist's joints plot of ``docs/wrist.md`` (``python -m
  measurement.study.wrist_plot``).
"""
