"""Images with their times from a camera, a video file or a folder of images, and the pinhole
camera they were taken with: what the ROS-PC's vision sources and the render's video panel read.

- `media.spec`: the media grammar (``camera``, ``camera:N``, a video file, a folder of images)
  and its parser, `parse_media` giving a `MediaSpec`;
- `media.readers`: the readers (OpenCV) of each medium, `open_reader`, and the `CapturedImage`s
  they give;
- `media.pinhole`: `PinholeCamera`, a centred pinhole camera of a horizontal field of view, and
  the field of view's default and range;
- `media.errors`: the package's errors.

Error tree::

    MediaError                root: a medium that cannot be named, opened or decoded
    └── CameraModelError      a pinhole camera out of range (also a ValueError)

The ROS-PC's `teleop_server.errors.MediaError` derives from `MediaError` (and from its own
`SourceError`); its sources raise that one. The pose estimator stays in the ROS-PC. This package
imports nothing of the project.
"""
