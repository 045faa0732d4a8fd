"""The TCP server of the ROS-PC and what feeds it:

- `server`: `TeleopServer`, the producer (source, pipeline, packets) and the listener;
- `settings`: `ServingSettings`, what the server takes of the configuration (and `admits`);
- `summary`: what a run did (`ServerSummary`) and its shutdown lines;
- `fanout`: one client's connection, its backlog and its statistics;
- `pacing`: the absolute deadlines at which frames are sent at their recorded times;
- `threaded_frames`: a blocking source (a camera, the pose model) run in a worker thread.
"""
