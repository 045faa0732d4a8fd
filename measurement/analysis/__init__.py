"""The shared analysis of the measurement tools: figures on arrays and logs, no command line.

- `percentiles`: cyclictest's command, run and latency percentiles (the jitter's reference);
- `steal`: the hypervisor's steal time from /proc/stat;
- `latency`: the end-to-end latency, the server's send log joined with the client's ticks;
- `tracking`: tracking error and lag of one joint signal behind another;
- `arm_error`, `arm_follow`, `arm_stream`: SPEC 4's arm error, of a target stream and of the
  measured robot at its best delay, and the stream of a source through the server's pipeline;
- `followable`, `arm_bound`: what a robot within its limits could follow at best.
"""
