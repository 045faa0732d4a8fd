"""Skeleton sources that replay what was recorded or made up, at their own recorded times:

- `jsonl`: JSON Lines recordings, read with exact error positions and written;
- `bvh`, `bvh_fk`, `bvh_mappings`: BVH motion capture (the file, its forward kinematics, the
  joint-name mappings);
- `virtual_camera`: the virtual depth camera a BVH performer or the synthetic operator is seen
  from (world points to the camera optical frame);
- `synthetic`: the synthetic operator;
- `convert`: BVH to JSON Lines (`teleop-server convert-bvh`);
- `text_file`: a recording's text read whole, the error naming the file.
"""
