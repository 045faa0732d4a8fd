"""A real camera, a video file or a folder of images as a skeleton source, through a pose
estimator:

- `settings`: `CameraSettings`, the flags and ``[camera]`` table of these sources;
- `latest`: the newest image of a live medium, read by a grabber thread;
- `estimator`: the pose estimator (BlazePose);
- `landmarks`: its 33 landmarks to a skeleton frame's named points;
- `pose_source`: all of it as a `Source`;
- `preview`: the newest estimated image with its pose drawn, as a JPEG (``--preview``);
- `stillness`: ``--calibrate-s``, frames held back until the operator stands still.

The images with their times (a camera device, a video or a folder, read by OpenCV) and the
pinhole camera are the ground floor's `media`.
"""
