<?xml version="1.0"?>
<!--
  exorl passive human (Case 3): a rigid 61 kg body strapped into the exoskeleton.
  Segment masses, centre-of-mass positions and radii of gyration from Winter's anthropometric
  table (D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., 2009, Table 4.1)
  for a body mass of 61 kg, with the segment lengths of the exoskeleton it wears (thigh and
  shank 0.42 m, ankle 0.09 m above the sole: a stature of about 1.71 m):
    head-arms-trunk (HAT) 0.678 M, CoM 0.626 of the 0.49 m trochanter-shoulder length above the hips;
    thigh 0.100 M, CoM 0.433 L below the hip, radius of gyration 0.323 L;
    shank 0.0465 M, CoM 0.433 L below the knee, radius of gyration 0.302 L;
    foot 0.0145 M, radius of gyration 0.475 of the 0.26 m foot length.
  The upper body is one rigid HAT link (its joints welded). Hips are spherical joints (3 DoF;
  the axis given is the flexion axis, along which the hip starts at the exoskeleton's hip angle);
  knees 1 DoF; ankles dorsi/plantar and inversion/eversion on the exoskeleton's axes through a
  10 g link. Frames coincide with the exoskeleton's at rest:
  the human pelvis frame is the exoskeleton pelvis frame, hips at y = +-0.10 m.
  Passive joint stiffness and damping (standing for passive muscle forces) are in presets.toml.
-->
<robot name="exorl_human">
  <link name="human_pelvis">
    <inertial><origin xyz="0 0 0.31"/><mass value="41.338"/>
      <inertia ixx="2.44" ixy="0" ixz="0" iyy="2.44" iyz="0" izz="0.45"/></inertial>
    <visual><origin xyz="0 0 0.31"/><geometry><box size="0.20 0.32 0.62"/></geometry></visual>
  </link>

  <link name="human_thigh_l">
    <inertial><origin xyz="0 0 -0.182"/><mass value="6.1"/>
      <inertia ixx="0.1124" ixy="0" ixz="0" iyy="0.1124" iyz="0" izz="0.025"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.07" length="0.40"/></geometry></visual>
  </link>
  <joint name="human_hip_l" type="spherical">
    <parent link="human_pelvis"/><child link="human_thigh_l"/>
    <origin xyz="0 0.10 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="human_shank_l">
    <inertial><origin xyz="0 0 -0.182"/><mass value="2.8365"/>
      <inertia ixx="0.0456" ixy="0" ixz="0" iyy="0.0456" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.045" length="0.40"/></geometry></visual>
  </link>
  <joint name="human_knee_l" type="revolute">
    <parent link="human_thigh_l"/><child link="human_shank_l"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.3" effort="0" velocity="20"/>
  </joint>
  <link name="human_ankle_l">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="human_ankle_dp_l" type="revolute">
    <parent link="human_shank_l"/><child link="human_ankle_l"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 -1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="20"/>
  </joint>
  <link name="human_foot_l">
    <inertial><origin xyz="0.015 0 -0.01"/><mass value="0.8845"/>
      <inertia ixx="0.0010" ixy="0" ixz="0" iyy="0.0135" iyz="0" izz="0.0140"/></inertial>
    <visual><origin xyz="0.015 0 0.0"/><geometry><box size="0.24 0.08 0.04"/></geometry></visual>
  </link>
  <joint name="human_ankle_ie_l" type="revolute">
    <parent link="human_ankle_l"/><child link="human_foot_l"/>
    <origin xyz="0 0 -0.04"/><axis xyz="-1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="20"/>
  </joint>

  <link name="human_thigh_r">
    <inertial><origin xyz="0 0 -0.182"/><mass value="6.1"/>
      <inertia ixx="0.1124" ixy="0" ixz="0" iyy="0.1124" iyz="0" izz="0.025"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.07" length="0.40"/></geometry></visual>
  </link>
  <joint name="human_hip_r" type="spherical">
    <parent link="human_pelvis"/><child link="human_thigh_r"/>
    <origin xyz="0 -0.10 0"/><axis xyz="0 -1 0"/>
  </joint>
  <link name="human_shank_r">
    <inertial><origin xyz="0 0 -0.182"/><mass value="2.8365"/>
      <inertia ixx="0.0456" ixy="0" ixz="0" iyy="0.0456" iyz="0" izz="0.004"/></inertial>
    <visual><origin xyz="0 0 -0.21"/><geometry><cylinder radius="0.045" length="0.40"/></geometry></visual>
  </link>
  <joint name="human_knee_r" type="revolute">
    <parent link="human_thigh_r"/><child link="human_shank_r"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.3" effort="0" velocity="20"/>
  </joint>
  <link name="human_ankle_r">
    <inertial><mass value="0.01"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <joint name="human_ankle_dp_r" type="revolute">
    <parent link="human_shank_r"/><child link="human_ankle_r"/>
    <origin xyz="0 0 -0.42"/><axis xyz="0 -1 0"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="20"/>
  </joint>
  <link name="human_foot_r">
    <inertial><origin xyz="0.015 0 -0.01"/><mass value="0.8845"/>
      <inertia ixx="0.0010" ixy="0" ixz="0" iyy="0.0135" iyz="0" izz="0.0140"/></inertial>
    <visual><origin xyz="0.015 0 0.0"/><geometry><box size="0.24 0.08 0.04"/></geometry></visual>
  </link>
  <joint name="human_ankle_ie_r" type="revolute">
    <parent link="human_ankle_r"/><child link="human_foot_r"/>
    <origin xyz="0 0 -0.04"/><axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="20"/>
  </joint>
</robot>
