"""The Comau Smart5 SiX's retargeting kit (SPEC section 4): an operator's skeleton frame to the
six values of a `j` (joints) or `i` (ik) packet.

- `retarget`: the retargeter, joints mode (thesis eqs. 4.6-4.12) and ik mode (eq. 4.14);
- `wrist`: the continuous wrist (joints 4-6 in the robot's forearm frame, its singular band,
  `WristSettings`, the `[wrist]` table);
- `thesis_wrist`: the thesis's own wrist equations (`--wrist thesis`);
- `hand`: the hand's geometry (the wrist quaternion, the PCA hand direction);
- `singular_bands`: the shoulder's and the wrist's singular bands, their defaults and bounds;
- `pipeline`: `TargetPipeline`, retargeting, continuous angles and the filter, frame by frame;
- `setup`: the pipeline from the server's configuration (`comau_pipeline`);
- `kit`: what applies to the Comau (its packets, modes, flags), for the server's checks.

The robot's kinematics (the forearm frame of the continuous wrist) are read from
`comau_description`, never from the LPC's kit.
"""
