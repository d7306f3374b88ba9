<?xml version="1.0"?>
<!--
  Sagittal LittleDog: the body and two legs with knees, hip pitch and knee
  actuated on each. Written for footfall from LittleDog's published link
  masses, inertias, joint offsets and limits (../shared/LITTLEDOG.md). The
  left and right legs at each end are merged into one (masses and inertias
  summed); the four hip-roll links, which hip roll no longer moves, are part
  of the body: 1.8 kg + 4 x 0.0623 kg, and the body inertia below includes
  them about the body origin (parallel axes). Total mass 2.7464 kg.

  Base: a URDF `planar` joint named `base` with axis (0, -1, 0), as on the
  straight-leg robot: base_x = world x, base_y = world z, base_qz = pitch,
  counter-clockwise in the side view (x right, z up), nose up positive.
  Hip and knee joints: revolute about (0, -1, 0), so every angle reads
  counter-clockwise in the side view; a positive hip angle swings the thigh
  forward. LittleDog's own joints turn about +y, so its published angles and
  limits appear here with the opposite sign. Zero is the leg straight down.
  Home pose: front hip -1, front knee +1.55, back hip +1, back knee -1.55
  (front knees point backward, back knees forward); the foot centres are then
  0.1384 m below the hips, and with the foot spheres on the ground the body
  origin is 0.1487 m up.

  Foot: a sphere of radius 0.0103 m centred at (-0.0265, 0, -0.0985) in the
  front lower leg's frame, (+0.0265, 0, -0.0985) in the back one's. Shank
  collision: a capsule of radius 0.006 m (the shank rod) from 3 to 83 mm below
  the knee, along the line of LittleDog's published capsule (0.012 m radius,
  an envelope of the leg, fatter than the foot), so that the foot sphere stays
  the lowest point of a tilted shank. LittleDog's legs hang beside its body
  (their hip pitch axes are 0.06 m out, the body is 0.055 m half wide), so
  footfall's simulation does not collide the legs with the body; the front
  and back legs of one side are in one plane and do collide.

  Limits, where LittleDog publishes none (chosen, not measured):
  effort 5 N m per merged joint, 2.5 N m per real motor, the straight-leg
  model's assumption; velocity 15 rad/s, about twice the fastest joint
  motion the paper's gaits need on this robot, and what keeps a planner from
  snapping a leg at push-off.
-->
<robot name="sagittal_littledog">
  <material name="body_grey"><color rgba="0.35 0.38 0.42 1"/></material>
  <material name="front_orange"><color rgba="0.90 0.45 0.10 1"/></material>
  <material name="back_blue"><color rgba="0.15 0.45 0.85 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0492"/>
      <inertia ixx="0.002023" ixy="0" ixz="0" iyy="0.011780" iyz="0" izz="0.011778"/>
    </inertial>
    <visual>
      <geometry><box size="0.33 0.11 0.05"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision name="body_box">
      <geometry><box size="0.33 0.11 0.05"/></geometry>
    </collision>
  </link>

  <joint name="base" type="planar">
    <parent link="world"/>
    <child link="body"/>
    <axis xyz="0 -1 0"/>
  </joint>

  <!-- front leg -->
  <link name="front_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.2558"/>
      <inertia ixx="1.64e-4" ixy="0" ixz="0" iyy="1.78e-4" iyz="0" izz="3.0e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="front_orange"/>
    </visual>
  </link>
  <joint name="front_hip" type="revolute">
    <parent link="body"/>
    <child link="front_upper_leg"/>
    <origin xyz="0.101 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.4" upper="3.5" effort="5.0" velocity="15.0"/>
  </joint>
  <link name="front_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0928"/>
      <inertia ixx="7.6e-5" ixy="0" ixz="0" iyy="7.0e-5" iyz="0" izz="8.0e-6"/>
    </inertial>
    <visual>
      <origin xyz="-0.01325 0 -0.04925" rpy="0 0.2630 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="front_orange"/>
    </visual>
    <visual>
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="front_orange"/>
    </visual>
    <collision name="front_shank">
      <origin xyz="-0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="front_foot">
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="front_knee" type="revolute">
    <parent link="front_upper_leg"/>
    <child link="front_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0" upper="3.1" effort="5.0" velocity="15.0"/>
  </joint>

  <!-- back leg -->
  <link name="back_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.2558"/>
      <inertia ixx="1.64e-4" ixy="0" ixz="0" iyy="1.78e-4" iyz="0" izz="3.0e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="back_blue"/>
    </visual>
  </link>
  <joint name="back_hip" type="revolute">
    <parent link="body"/>
    <child link="back_upper_leg"/>
    <origin xyz="-0.101 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.5" upper="2.4" effort="5.0" velocity="15.0"/>
  </joint>
  <link name="back_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0928"/>
      <inertia ixx="7.6e-5" ixy="0" ixz="0" iyy="7.0e-5" iyz="0" izz="8.0e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.01325 0 -0.04925" rpy="0 -0.2630 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="back_blue"/>
    </visual>
    <visual>
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="back_blue"/>
    </visual>
    <collision name="back_shank">
      <origin xyz="0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="back_foot">
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="back_knee" type="revolute">
    <parent link="back_upper_leg"/>
    <child link="back_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3.1" upper="1.0" effort="5.0" velocity="15.0"/>
  </joint>

  <transmission type="SimpleTransmission" name="front_hip_trans">
    <actuator name="front_hip_motor"/>
    <joint name="front_hip"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_knee_trans">
    <actuator name="front_knee_motor"/>
    <joint name="front_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_hip_trans">
    <actuator name="back_hip_motor"/>
    <joint name="back_hip"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_knee_trans">
    <actuator name="back_knee_motor"/>
    <joint name="back_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
