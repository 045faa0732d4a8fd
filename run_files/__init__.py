"""The files of a run folder, each with one owner: their names, their formats, each writer with
its reader. A ground-floor package: it imports nothing of the project but `protocol`, so the
ROS-PC that writes the logs, the LPC that writes the report and the CSV, and the tools that read
them all import it.

- `run_files.names`: the run folder's file names, one constant each;
- `run_files.send_log`: the server's send log (``seq frame_ns sent_ns``), `SendLog` and
  `read_send_log`;
- `run_files.frame_log`: the server's frame log (one JSON skeleton per packet), `FrameLog` and
  `read_frame_log`; `run_files.frame_tail`: the same log followed as it grows;
- `run_files.batched`: the background writer both logs share (the send path only appends);
- `run_files.report`: the client's JSON report (and the demo's summary) read back;
- `run_files.trajectory`: the client's per-tick CSV, its columns and its readers (the writer is
  the LPC's, after the run).

Error tree::

    RunFileError            root: a run file cannot be written or read (the message names it)
    ├── LogWriteError       a log cannot be written (its folder, the disk)
    └── FileFormatError     a file missing, or not of its format (also a ValueError)
"""
