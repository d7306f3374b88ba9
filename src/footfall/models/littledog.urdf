<?xml version="1.0"?>
<!--
  LittleDog in 3D: the body and four legs, hip roll, hip pitch and knee
  actuated on each (12 joints). Written for footfall from LittleDog's
  published link masses, inertias, joint offsets and limits
  (../shared/LITTLEDOG.md). Total mass 2.7464 kg.

  Base: no joint to the world, so the body floats free (Drake names its
  quaternion floating joint `body`: q = (qw, qx, qy, qz, x, y, z) and
  v = (angular velocity, linear velocity), both in world axes). Body frame:
  x forward, y left, z up.
  Joints as on LittleDog: hip roll about +x, hip pitch and knee about +y, zero
  with the leg straight down. Home pose: hip roll +0.1 (left legs) / -0.1
  (right legs), hip pitch +1 (front) / -1 (back), knee -1.55 (front) / +1.55
  (back): front knees point backward, back knees forward.

  Foot: a sphere of radius 0.0103 m centred at (-0.0265, 0, -0.0985) in a
  front lower leg's frame, (+0.0265, 0, -0.0985) in a back one's. Shank
  collision: a capsule of radius 0.006 m (the shank rod) from 3 to 83 mm below
  the knee, as on footfall's sagittal LittleDog, so that the foot sphere stays
  the lowest point of a tilted shank (LittleDog's published 0.012 m capsule is
  an envelope fatter than the foot).

  Limits, where LittleDog publishes none (chosen, not measured): effort
  2.5 N m per motor and velocity 15 rad/s, what footfall's sagittal LittleDog
  assumes for each real motor (its merged joints have twice the effort).
-->
<robot name="littledog">
  <material name="body_grey"><color rgba="0.35 0.38 0.42 1"/></material>
  <material name="front_orange"><color rgba="0.90 0.45 0.10 1"/></material>
  <material name="back_blue"><color rgba="0.15 0.45 0.85 1"/></material>

  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.001625" ixy="0" ixz="0" iyy="0.009178" iyz="0" izz="0.008794"/>
    </inertial>
    <visual>
      <geometry><box size="0.33 0.11 0.05"/></geometry>
      <material name="body_grey"/>
    </visual>
    <collision name="body_box">
      <geometry><box size="0.33 0.11 0.05"/></geometry>
    </collision>
  </link>

  <!-- front left leg -->
  <link name="front_left_hip">
    <inertial>
      <origin xyz="0 0.0029 0" rpy="0 0 0"/>
      <mass value="0.0623"/>
      <inertia ixx="4e-6" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
  </link>
  <joint name="front_left_hip_roll" type="revolute">
    <parent link="body"/>
    <child link="front_left_hip"/>
    <origin xyz="0.101 0.03625 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="front_left_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.1279"/>
      <inertia ixx="8.2e-5" ixy="0" ixz="0" iyy="8.9e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="front_orange"/>
    </visual>
  </link>
  <joint name="front_left_hip_pitch" type="revolute">
    <parent link="front_left_hip"/>
    <child link="front_left_upper_leg"/>
    <origin xyz="0 0.0236 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.5" upper="2.4" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="front_left_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0464"/>
      <inertia ixx="3.8e-5" ixy="0" ixz="0" iyy="3.5e-5" iyz="0" izz="4e-6"/>
    </inertial>
    <visual>
      <origin xyz="-0.01325 0 -0.04925" rpy="0 0.263 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="front_orange"/>
    </visual>
    <visual>
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="front_orange"/>
    </visual>
    <collision name="front_left_shank">
      <origin xyz="-0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="front_left_foot">
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="front_left_knee" type="revolute">
    <parent link="front_left_upper_leg"/>
    <child link="front_left_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="1.0" effort="2.5" velocity="15.0"/>
  </joint>

  <!-- front right leg -->
  <link name="front_right_hip">
    <inertial>
      <origin xyz="0 -0.0029 0" rpy="0 0 0"/>
      <mass value="0.0623"/>
      <inertia ixx="4e-6" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
  </link>
  <joint name="front_right_hip_roll" type="revolute">
    <parent link="body"/>
    <child link="front_right_hip"/>
    <origin xyz="0.101 -0.03625 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="front_right_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.1279"/>
      <inertia ixx="8.2e-5" ixy="0" ixz="0" iyy="8.9e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="front_orange"/>
    </visual>
  </link>
  <joint name="front_right_hip_pitch" type="revolute">
    <parent link="front_right_hip"/>
    <child link="front_right_upper_leg"/>
    <origin xyz="0 -0.0236 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.5" upper="2.4" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="front_right_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0464"/>
      <inertia ixx="3.8e-5" ixy="0" ixz="0" iyy="3.5e-5" iyz="0" izz="4e-6"/>
    </inertial>
    <visual>
      <origin xyz="-0.01325 0 -0.04925" rpy="0 0.263 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="front_orange"/>
    </visual>
    <visual>
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="front_orange"/>
    </visual>
    <collision name="front_right_shank">
      <origin xyz="-0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="front_right_foot">
      <origin xyz="-0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="front_right_knee" type="revolute">
    <parent link="front_right_upper_leg"/>
    <child link="front_right_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="1.0" effort="2.5" velocity="15.0"/>
  </joint>

  <!-- back left leg -->
  <link name="back_left_hip">
    <inertial>
      <origin xyz="0 0.0029 0" rpy="0 0 0"/>
      <mass value="0.0623"/>
      <inertia ixx="4e-6" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
  </link>
  <joint name="back_left_hip_roll" type="revolute">
    <parent link="body"/>
    <child link="back_left_hip"/>
    <origin xyz="-0.101 0.03625 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="back_left_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.1279"/>
      <inertia ixx="8.2e-5" ixy="0" ixz="0" iyy="8.9e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="back_blue"/>
    </visual>
  </link>
  <joint name="back_left_hip_pitch" type="revolute">
    <parent link="back_left_hip"/>
    <child link="back_left_upper_leg"/>
    <origin xyz="0 0.0236 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="3.5" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="back_left_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0464"/>
      <inertia ixx="3.8e-5" ixy="0" ixz="0" iyy="3.5e-5" iyz="0" izz="4e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.01325 0 -0.04925" rpy="0 -0.263 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="back_blue"/>
    </visual>
    <visual>
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="back_blue"/>
    </visual>
    <collision name="back_left_shank">
      <origin xyz="0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="back_left_foot">
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="back_left_knee" type="revolute">
    <parent link="back_left_upper_leg"/>
    <child link="back_left_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="3.1" effort="2.5" velocity="15.0"/>
  </joint>

  <!-- back right leg -->
  <link name="back_right_hip">
    <inertial>
      <origin xyz="0 -0.0029 0" rpy="0 0 0"/>
      <mass value="0.0623"/>
      <inertia ixx="4e-6" ixy="0" ixz="0" iyy="1.5e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
  </link>
  <joint name="back_right_hip_roll" type="revolute">
    <parent link="body"/>
    <child link="back_right_hip"/>
    <origin xyz="-0.101 -0.03625 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="back_right_upper_leg">
    <inertial>
      <origin xyz="0 0 -0.0166" rpy="0 0 0"/>
      <mass value="0.1279"/>
      <inertia ixx="8.2e-5" ixy="0" ixz="0" iyy="8.9e-5" iyz="0" izz="1.5e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0375" rpy="0 0 0"/>
      <geometry><box size="0.016 0.02 0.075"/></geometry>
      <material name="back_blue"/>
    </visual>
  </link>
  <joint name="back_right_hip_pitch" type="revolute">
    <parent link="back_right_hip"/>
    <child link="back_right_upper_leg"/>
    <origin xyz="0 -0.0236 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="3.5" effort="2.5" velocity="15.0"/>
  </joint>
  <link name="back_right_lower_leg">
    <inertial>
      <origin xyz="0 0 -0.0202" rpy="0 0 0"/>
      <mass value="0.0464"/>
      <inertia ixx="3.8e-5" ixy="0" ixz="0" iyy="3.5e-5" iyz="0" izz="4e-6"/>
    </inertial>
    <visual>
      <origin xyz="0.01325 0 -0.04925" rpy="0 -0.263 0"/>
      <geometry><cylinder radius="0.006" length="0.102"/></geometry>
      <material name="back_blue"/>
    </visual>
    <visual>
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
      <material name="back_blue"/>
    </visual>
    <collision name="back_right_shank">
      <origin xyz="0.0265 0 -0.043" rpy="0 0 0"/>
      <geometry><capsule radius="0.006" length="0.08"/></geometry>
    </collision>
    <collision name="back_right_foot">
      <origin xyz="0.0265 0 -0.0985" rpy="0 0 0"/>
      <geometry><sphere radius="0.0103"/></geometry>
    </collision>
  </link>
  <joint name="back_right_knee" type="revolute">
    <parent link="back_right_upper_leg"/>
    <child link="back_right_lower_leg"/>
    <origin xyz="0 0 -0.0751" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="3.1" effort="2.5" velocity="15.0"/>
  </joint>
  <transmission type="SimpleTransmission" name="front_left_hip_roll_trans">
    <actuator name="front_left_hip_roll_motor"/>
    <joint name="front_left_hip_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_left_hip_pitch_trans">
    <actuator name="front_left_hip_pitch_motor"/>
    <joint name="front_left_hip_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_left_knee_trans">
    <actuator name="front_left_knee_motor"/>
    <joint name="front_left_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_right_hip_roll_trans">
    <actuator name="front_right_hip_roll_motor"/>
    <joint name="front_right_hip_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_right_hip_pitch_trans">
    <actuator name="front_right_hip_pitch_motor"/>
    <joint name="front_right_hip_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="front_right_knee_trans">
    <actuator name="front_right_knee_motor"/>
    <joint name="front_right_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_left_hip_roll_trans">
    <actuator name="back_left_hip_roll_motor"/>
    <joint name="back_left_hip_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_left_hip_pitch_trans">
    <actuator name="back_left_hip_pitch_motor"/>
    <joint name="back_left_hip_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_left_knee_trans">
    <actuator name="back_left_knee_motor"/>
    <joint name="back_left_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_right_hip_roll_trans">
    <actuator name="back_right_hip_roll_motor"/>
    <joint name="back_right_hip_roll"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_right_hip_pitch_trans">
    <actuator name="back_right_hip_pitch_motor"/>
    <joint name="back_right_hip_pitch"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
  <transmission type="SimpleTransmission" name="back_right_knee_trans">
    <actuator name="back_right_knee_motor"/>
    <joint name="back_right_knee"/>
    <mechanicalReduction>1</mechanicalReduction>
  </transmission>
</robot>
