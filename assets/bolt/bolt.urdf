<?xml version="1.0"?>
<!--
  Bolt, the open-source biped of the Open Dynamic Robot Initiative, written for gaitlab from the
  published robot description (robot_properties_bolt, BSD-3-Clause): masses, CoMs, inertias,
  joint origins and axes as published; simple boxes, cylinders and spheres for geometry.

  Feet: a point foot. The published ankle is passive and the published foot is massless, so a
  passive ankle transmits no torque and the foot acts as a point contact; modelling it as a
  massless ankle link would add a degree of freedom with no inertia, which a 1 kHz simulation
  cannot integrate stably. Each FOOT link is fixed to its LOWER_LEG at the published ankle origin
  and carries a 0.016 m sphere: the contact point sits 0.016 m below the foot frame, as on the
  robot. The feet are massless, so the total mass is the published 1.25387789 kg. Their
  <inertial> says so explicitly: a tool that defaults a link without one to 1 kg (PyBullet)
  would otherwise weigh Bolt at 3.25 kg.

  Limits: effort 2.7 N·m is the hardware's peak joint torque (0.025 N·m/A × gear 9 × 12 A),
  velocity 80 rad/s. Position limits are generous ranges, not hardware stops.
-->
<robot name="bolt">
  <material name="body"><color rgba="0.55 0.58 0.62 1"/></material>
  <material name="left"><color rgba="0.85 0.45 0.20 1"/></material>
  <material name="right"><color rgba="0.20 0.50 0.85 1"/></material>
  <material name="foot"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.61436936"/>
      <inertia ixx="0.00578574" ixy="0" ixz="0" iyy="0.01938108" iyz="0" izz="0.02476124"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.14 0.06"/></geometry>
      <material name="body"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.14 0.06"/></geometry>
    </collision>
  </link>
  <link name="FL_SHOULDER">
    <inertial>
      <origin xyz="0.01708256 -0.00446892 -0.0109583" rpy="0 0 0"/>
      <mass value="0.14004265"/>
      <inertia ixx="7.443e-05" ixy="1.48e-06" ixz="2.154e-05" iyy="0.00013847" iyz="-1.096e-05" izz="9.002e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0 0.005 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.06"/></geometry>
      <material name="left"/>
    </visual>
    <collision>
      <origin xyz="0.0 0.005 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.06"/></geometry>
    </collision>
  </link>
  <link name="FL_UPPER_LEG">
    <inertial>
      <origin xyz="1.377e-05 0.01935853 -0.118707" rpy="0 0 0"/>
      <mass value="0.14853845"/>
      <inertia ixx="0.00041107" ixy="0" ixz="9e-08" iyy="0.00041193" iyz="-4.671e-05" izz="3.024e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0.0187 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.17"/></geometry>
      <material name="left"/>
    </visual>
    <collision>
      <origin xyz="0 0.0187 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.17"/></geometry>
    </collision>
  </link>
  <link name="FL_LOWER_LEG">
    <inertial>
      <origin xyz="0 0.00836718 -0.11591877" rpy="0 0 0"/>
      <mass value="0.03117243"/>
      <inertia ixx="0.00011487" ixy="0" ixz="0" iyy="0.00011556" iyz="-1.9e-06" izz="2.2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 0.004 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.16"/></geometry>
      <material name="left"/>
    </visual>
    <collision>
      <origin xyz="0 0.004 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.16"/></geometry>
    </collision>
  </link>
  <link name="FL_FOOT">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
    </collision>
  </link>
  <joint name="FL_HAA" type="revolute">
    <parent link="base_link"/>
    <child link="FL_SHOULDER"/>
    <origin xyz="0 0.0636 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FL_HFE" type="revolute">
    <parent link="FL_SHOULDER"/>
    <child link="FL_UPPER_LEG"/>
    <origin xyz="0 0.0145 -0.0386" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FL_KFE" type="revolute">
    <parent link="FL_UPPER_LEG"/>
    <child link="FL_LOWER_LEG"/>
    <origin xyz="0 0.0374 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FL_ANKLE" type="fixed">
    <parent link="FL_LOWER_LEG"/>
    <child link="FL_FOOT"/>
    <origin xyz="0 0.008 -0.2" rpy="0 0 0"/>
  </joint>
  <link name="FR_SHOULDER">
    <inertial>
      <origin xyz="0.01708233 0.00447099 -0.01095846" rpy="0 0 0"/>
      <mass value="0.14004412"/>
      <inertia ixx="7.442e-05" ixy="-1.48e-06" ixz="2.154e-05" iyy="0.00013848" iyz="1.095e-05" izz="9.001e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0 -0.005 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.06"/></geometry>
      <material name="right"/>
    </visual>
    <collision>
      <origin xyz="0.0 -0.005 -0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.03 0.06"/></geometry>
    </collision>
  </link>
  <link name="FR_UPPER_LEG">
    <inertial>
      <origin xyz="-1.377e-05 -0.01935853 -0.118707" rpy="0 0 0"/>
      <mass value="0.14853845"/>
      <inertia ixx="0.00041107" ixy="0" ixz="-9e-08" iyy="0.00041193" iyz="4.671e-05" izz="3.024e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.0187 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.17"/></geometry>
      <material name="right"/>
    </visual>
    <collision>
      <origin xyz="0 -0.0187 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.015" length="0.17"/></geometry>
    </collision>
  </link>
  <link name="FR_LOWER_LEG">
    <inertial>
      <origin xyz="0 -0.00836718 -0.11591877" rpy="0 0 0"/>
      <mass value="0.03117243"/>
      <inertia ixx="0.00011487" ixy="0" ixz="0" iyy="0.00011556" iyz="1.9e-06" izz="2.2e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.004 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.16"/></geometry>
      <material name="right"/>
    </visual>
    <collision>
      <origin xyz="0 -0.004 -0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.01" length="0.16"/></geometry>
    </collision>
  </link>
  <link name="FR_FOOT">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
      <material name="foot"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
    </collision>
  </link>
  <joint name="FR_HAA" type="revolute">
    <parent link="base_link"/>
    <child link="FR_SHOULDER"/>
    <origin xyz="0 -0.0636 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="1.0" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FR_HFE" type="revolute">
    <parent link="FR_SHOULDER"/>
    <child link="FR_UPPER_LEG"/>
    <origin xyz="0 -0.0145 -0.0386" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FR_KFE" type="revolute">
    <parent link="FR_UPPER_LEG"/>
    <child link="FR_LOWER_LEG"/>
    <origin xyz="0 -0.0374 -0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="2.7" velocity="80"/>
  </joint>
  <joint name="FR_ANKLE" type="fixed">
    <parent link="FR_LOWER_LEG"/>
    <child link="FR_FOOT"/>
    <origin xyz="0 -0.008 -0.2" rpy="0 0 0"/>
  </joint>
</robot>
