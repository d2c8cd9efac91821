<?xml version="1.0"?>
<!--
  exorl lower-extremity exoskeleton (the paper's prototype, simplified to boxes and cylinders).
  Frames: x forward, y left, z up; all joints at zero give the upright standing pose.
  Total mass 20.4 kg: waist structure 6.0, battery 2.2 (on the back of the waist), and per side
  thigh 2.6, shank 2.0, ankle yoke 0.3, foot 1.2. The foot's geometric centre is 1.5 cm ahead of the ankle. Inertias are those of the collision/visual solids.
  Each foot carries four 3-axis force sensors, the collisions named sensor_*, at the corners of its
  sole: they are the foot's only contact with the ground (the plate itself is visual only).
  Joint sign conventions (positive =): hip flexion, knee flexion, ankle dorsiflexion, ankle inversion.
  The ankle is two revolutes on offset axes: dorsi/plantar at the yoke top, inversion/eversion 4 cm below.
-->
<robot name="exorl_exo">
  <link name="pelvis">
    <inertial>
      <origin xyz="0.06 0 0.06"/>
      <mass value="6.0"/>
      <inertia ixx="0.0761" ixy="0" ixz="0" iyy="0.0313" iyz="0" izz="0.0848"/>
    </inertial>
    <visual><origin xyz="0.06 0 0.06"/><geometry><box size="0.20 0.36 0.15"/></geometry></visual>
    <collision name="waist"><origin xyz="0.06 0 0.06"/><geometry><box size="0.20 0.36 0.15"/></geometry></collision>
  </link>

  <link name="battery">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.2"/>
      <inertia ixx="0.0115" ixy="0" ixz="0" iyy="0.0053" iyz="0" izz="0.0085"/>
    </inertial>
    <visual><geometry><box size="0.08 0.20 0.15"/></geometry></visual>
  </link>
  <joint name="battery_mount" type="fixed">
    <parent link="pelvis"/><child link="battery"/>
    <origin xyz="-0.12 0 0.10"/>
  </joint>

  <!-- left leg -->
  <link name="thigh_l">
    <inertial><origin xyz="0 0 -0.18"/><mass value="2.6"/>
      <inertia ixx="0.0398" ixy="0" ixz="0" iyy="0.0398" iyz="0" izz="0.00325"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.05" length="0.34"/></geometry></visual>
    <collision name="thigh"><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.05" length="0.30"/></geometry></collision>
  </link>
  <joint name="hip_l" type="revolute">
    <parent link="pelvis"/><child link="thigh_l"/>
    <origin xyz="0 0.10 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.50" upper="2.10" effort="100" velocity="10"/>
  </joint>
  <link name="shank_l">
    <inertial><origin xyz="0 0 -0.19"/><mass value="2.0"/>
      <inertia ixx="0.0306" ixy="0" ixz="0" iyy="0.0306" iyz="0" izz="0.0025"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.045" length="0.34"/></geometry></visual>
    <collision name="shank"><origin xyz="0 0 -0.19"/><geometry><cylinder radius="0.045" length="0.26"/></geometry></collision>
  </link>
  <joint name="knee_l" type="revolute">
    <parent link="thigh_l"/><child link="shank_l"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.20" effort="100" velocity="10"/>
  </joint>
  <link name="ankle_l">
    <inertial><origin xyz="0 0 -0.02"/><mass value="0.3"/>
      <inertia ixx="0.00030" ixy="0" ixz="0" iyy="0.00030" iyz="0" izz="0.00020"/></inertial>
    <visual><origin xyz="0 0 -0.02"/><geometry><box size="0.06 0.07 0.05"/></geometry></visual>
  </link>
  <joint name="ankle_dp_l" type="revolute">
    <parent link="shank_l"/><child link="ankle_l"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 -1 0"/>
    <limit lower="-0.70" upper="0.75" effort="100" velocity="10"/>
  </joint>
  <link name="foot_l">
    <inertial><origin xyz="0.015 0 -0.02"/><mass value="1.2"/>
      <inertia ixx="0.00109" ixy="0" ixz="0" iyy="0.00685" iyz="0" izz="0.00776"/></inertial>
    <visual><origin xyz="0.015 0 -0.02"/><geometry><box size="0.26 0.10 0.02"/></geometry></visual>
    <collision name="sensor_front_left"><origin xyz="0.115 0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_front_right"><origin xyz="0.115 -0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_back_left"><origin xyz="-0.085 0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_back_right"><origin xyz="-0.085 -0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="ankle_ie_l" type="revolute">
    <parent link="ankle_l"/><child link="foot_l"/>
    <origin xyz="0 0 -0.04"/><axis xyz="-1 0 0"/>
    <limit lower="-0.35" upper="0.35" effort="100" velocity="10"/>
  </joint>

  <!-- right leg: the mirror image (inversion axis mirrored so that positive is inversion on both sides) -->
  <link name="thigh_r">
    <inertial><origin xyz="0 0 -0.18"/><mass value="2.6"/>
      <inertia ixx="0.0398" ixy="0" ixz="0" iyy="0.0398" iyz="0" izz="0.00325"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.05" length="0.34"/></geometry></visual>
    <collision name="thigh"><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.05" length="0.30"/></geometry></collision>
  </link>
  <joint name="hip_r" type="revolute">
    <parent link="pelvis"/><child link="thigh_r"/>
    <origin xyz="0 -0.10 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.50" upper="2.10" effort="100" velocity="10"/>
  </joint>
  <link name="shank_r">
    <inertial><origin xyz="0 0 -0.19"/><mass value="2.0"/>
      <inertia ixx="0.0306" ixy="0" ixz="0" iyy="0.0306" iyz="0" izz="0.0025"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.045" length="0.34"/></geometry></visual>
    <collision name="shank"><origin xyz="0 0 -0.19"/><geometry><cylinder radius="0.045" length="0.26"/></geometry></collision>
  </link>
  <joint name="knee_r" type="revolute">
    <parent link="thigh_r"/><child link="shank_r"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.20" effort="100" velocity="10"/>
  </joint>
  <link name="ankle_r">
    <inertial><origin xyz="0 0 -0.02"/><mass value="0.3"/>
      <inertia ixx="0.00030" ixy="0" ixz="0" iyy="0.00030" iyz="0" izz="0.00020"/></inertial>
    <visual><origin xyz="0 0 -0.02"/><geometry><box size="0.06 0.07 0.05"/></geometry></visual>
  </link>
  <joint name="ankle_dp_r" type="revolute">
    <parent link="shank_r"/><child link="ankle_r"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 -1 0"/>
    <limit lower="-0.70" upper="0.75" effort="100" velocity="10"/>
  </joint>
  <link name="foot_r">
    <inertial><origin xyz="0.015 0 -0.02"/><mass value="1.2"/>
      <inertia ixx="0.00109" ixy="0" ixz="0" iyy="0.00685" iyz="0" izz="0.00776"/></inertial>
    <visual><origin xyz="0.015 0 -0.02"/><geometry><box size="0.26 0.10 0.02"/></geometry></visual>
    <collision name="sensor_front_left"><origin xyz="0.115 0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_front_right"><origin xyz="0.115 -0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_back_left"><origin xyz="-0.085 0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision name="sensor_back_right"><origin xyz="-0.085 -0.045 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="ankle_ie_r" type="revolute">
    <parent link="ankle_r"/><child link="foot_r"/>
    <origin xyz="0 0 -0.04"/><axis xyz="1 0 0"/>
    <limit lower="-0.35" upper="0.35" effort="100" velocity="10"/>
  </joint>
</robot>
