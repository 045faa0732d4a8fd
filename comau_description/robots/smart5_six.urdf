<?xml version="1.0"?>
<!--
  Comau Smart5 SiX 6-1.4: a kinematic and dynamic stand-in built from primitives.

  Dimensions (m): d1 0.45 (base plate to axis 2), a1 0.15 (axis 1 to axis 2), a2 0.59 (upper arm),
  a3 0.13 (elbow offset, towards -x in the zero pose), d4 0.64707 (axis 3 to the wrist centre), d6 0.095
  (wrist centre to the flange).

  Zero pose (all joints 0): upper arm and forearm straight up, flange at (0.020, 0, 1.78207),
  flange frame parallel to the base frame. Calibration pose (0, 0, -90, 0, +90, 0) degrees: forearm
  horizontal, flange at (0.79707, 0, 1.075) pointing down.

  Joint directions (positive rotation): joint_1 about -Z (clockwise seen from above), joint_2 about +Y
  (leans forward), joint_3 about -Y, joint_4 about -X of its frame (the forearm direction, from the
  elbow to the wrist), joint_5 about +Y (pitches the flange down), joint_6 about -X of its frame (the
  flange normal). The frames of axes_4, axes_5 and axes_6 are turned by -90 degrees about Y so that
  their x axis runs along the forearm and the flange normal.

  The flange frame is the fixed link "flange" (child of axes_6, on the flange face): z is the flange
  normal, x and y parallel to the base frame in the zero pose. This is the frame that the kinematics
  module computes and that "i" packets command.

  Masses (total 160 kg, the data-sheet weight) are distributed over the primitives; each inertia is
  the one of its primitive (solid box or cylinder) about its centre.
-->
<robot name="comau_smart5_six">
  <material name="comau_blue"><color rgba="0.05 0.25 0.60 1"/></material>
  <material name="dark_grey"><color rgba="0.20 0.20 0.22 1"/></material>
  <material name="silver"><color rgba="0.75 0.75 0.78 1"/></material>

  <link name="world"/>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_comau"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- base: cylinder on the base plate, origin on axis 1 -->
  <link name="base_comau">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="45"/>
      <inertia ixx="0.694500" ixy="0" ixz="0" iyy="0.694500" iyz="0" izz="1.089000"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.2"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.2"/></geometry>
    </collision>
  </link>
  <!-- axis 1: vertical, positive clockwise seen from above -->
  <joint name="joint_1" type="revolute">
    <parent link="base_comau"/>
    <child link="axes_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.967059728" upper="2.967059728" velocity="2.443460953" effort="1200"/>
  </joint>
  <!-- turret (column) carrying axis 2 -->
  <link name="axes_1">
    <inertial>
      <origin xyz="0.06 0 0.325" rpy="0 0 0"/>
      <mass value="38"/>
      <inertia ixx="0.563983" ixy="0" ixz="0" iyy="0.756517" iyz="0" izz="0.924667"/>
    </inertial>
    <visual>
      <origin xyz="0.06 0 0.325" rpy="0 0 0"/>
      <geometry><box size="0.42 0.34 0.25"/></geometry>
      <material name="comau_blue"/>
    </visual>
    <collision>
      <origin xyz="0.06 0 0.325" rpy="0 0 0"/>
      <geometry><box size="0.42 0.34 0.25"/></geometry>
    </collision>
  </link>
  <!-- axis 2: a1 forward and d1 up from the base plate -->
  <joint name="joint_2" type="revolute">
    <parent link="axes_1"/>
    <child link="axes_2"/>
    <origin xyz="0.15 0 0.45" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.483529864" upper="2.705260341" velocity="2.792526803" effort="1500"/>
  </joint>
  <!-- upper arm, a2 long, straight up in the zero pose -->
  <link name="axes_2">
    <inertial>
      <origin xyz="0 0 0.295" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="1.413250" ixy="0" ixz="0" iyy="1.396250" iyz="0" izz="0.145000"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.295" rpy="0 0 0"/>
      <geometry><box size="0.16 0.18 0.73"/></geometry>
      <material name="comau_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.295" rpy="0 0 0"/>
      <geometry><box size="0.16 0.18 0.73"/></geometry>
    </collision>
  </link>
  <!-- axis 3: at the top of the upper arm, positive clockwise about Y -->
  <joint name="joint_3" type="revolute">
    <parent link="axes_2"/>
    <child link="axes_3"/>
    <origin xyz="0 0 0.59" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.967059728" upper="0.000000000" velocity="2.967059728" effort="700"/>
  </joint>
  <!-- elbow housing around axis 3, carries the forearm a3 behind it -->
  <link name="axes_3">
    <inertial>
      <origin xyz="-0.08 0 0" rpy="0 0 0"/>
      <mass value="25"/>
      <inertia ixx="0.220833" ixy="0" ixz="0" iyy="0.307500" iyz="0" izz="0.288333"/>
    </inertial>
    <visual>
      <origin xyz="-0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.22 0.24"/></geometry>
      <material name="comau_blue"/>
    </visual>
    <collision>
      <origin xyz="-0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.3 0.22 0.24"/></geometry>
    </collision>
  </link>
  <!-- axis 4: forearm roll; the frame is turned so that +x runs along the forearm -->
  <joint name="joint_4" type="revolute">
    <parent link="axes_3"/>
    <child link="axes_4"/>
    <origin xyz="-0.13 0 0" rpy="0 -1.5707963267948966 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.665191429" upper="3.665191429" velocity="7.853981634" effort="150"/>
  </joint>
  <!-- forearm, d4 from the elbow to the wrist centre -->
  <link name="axes_4">
    <inertial>
      <origin xyz="0.32 0 0" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.036750" ixy="0" ixz="0" iyy="0.330875" iyz="0" izz="0.330875"/>
    </inertial>
    <visual>
      <origin xyz="0.32 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.5"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0.32 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.07" length="0.5"/></geometry>
    </collision>
  </link>
  <!-- axis 5: wrist pitch at the wrist centre -->
  <joint name="joint_5" type="revolute">
    <parent link="axes_4"/>
    <child link="axes_5"/>
    <origin xyz="0.64707 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.268928028" upper="2.268928028" velocity="6.544984695" effort="150"/>
  </joint>
  <!-- wrist body around axis 5 -->
  <link name="axes_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.012667" ixy="0" ixz="0" iyy="0.009000" iyz="0" izz="0.012667"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
      <material name="comau_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.06" length="0.14"/></geometry>
    </collision>
  </link>
  <!-- axis 6: flange roll, d6 from the wrist centre; the joint frame sits on the flange face -->
  <joint name="joint_6" type="revolute">
    <parent link="axes_5"/>
    <child link="axes_6"/>
    <origin xyz="0.095 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-47.123889804" upper="47.123889804" velocity="9.599310886" effort="80"/>
  </joint>
  <!-- flange disc behind the flange face -->
  <link name="axes_6">
    <inertial>
      <origin xyz="-0.015 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001875" ixy="0" ixz="0" iyy="0.001050" iyz="0" izz="0.001050"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
      <material name="dark_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.015 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.03"/></geometry>
    </collision>
  </link>
  <!-- the flange frame: z the flange normal, parallel to the base frame in the zero pose -->
  <joint name="flange_fixed" type="fixed">
    <parent link="axes_6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <!-- tool adapter plate on the flange (ISO 9409-1-31.5) -->
  <link name="flange">
    <inertial>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000128" ixy="0" ixz="0" iyy="0.000128" iyz="0" izz="0.000248"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>
      <material name="silver"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.005" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.01"/></geometry>
    </collision>
  </link>
</robot>
