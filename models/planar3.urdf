<?xml version="1.0"?>
<!-- Planar 3-link arm of Tee & Yan (AOSC paper, section IV; ERRATA B7). Links of 1 m, masses 0.5 kg,
     Izz = 1.5, 1.0, 0.5 kg m^2 about the centre of mass, which sits at each link's proximal joint, so M(q)
     depends on q2 only. The joint axes are vertical: the arm moves on a horizontal plane and gravity does
     no work. Ixx = Iyy = Izz only make the rotational inertias physically valid; they do not enter M.
     The transmissions carry zero rotor inertia by default. The task point is frame "planar3_tip". -->
<robot name="planar3" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="planar3_base">
    <visual>
      <geometry><cylinder radius="0.12" length="0.05"/></geometry>
      <material name="base"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
  </link>
  <joint name="planar3_base_weld" type="fixed">
    <parent link="world"/>
    <child link="planar3_base"/>
  </joint>
  <link name="planar3_link_1">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1.5" ixy="0" ixz="0" iyy="1.5" iyz="0" izz="1.5"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="1.0"/></geometry>
      <material name="l1"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="planar3_link_2">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="1.0" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.0"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.045" length="1.0"/></geometry>
      <material name="l2"><color rgba="0.2 0.5 0.9 1"/></material>
    </visual>
  </link>
  <link name="planar3_link_3">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.5" ixy="0" ixz="0" iyy="0.5" iyz="0" izz="0.5"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="1.0"/></geometry>
      <material name="l3"><color rgba="0.2 0.75 0.3 1"/></material>
    </visual>
  </link>
  <link name="planar3_tip">
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="tip"><color rgba="0.8 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="planar3_joint_1" type="revolute">
    <parent link="planar3_base"/>
    <child link="planar3_link_1"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <joint name="planar3_joint_2" type="revolute">
    <parent link="planar3_link_1"/>
    <child link="planar3_link_2"/>
    <origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <joint name="planar3_joint_3" type="revolute">
    <parent link="planar3_link_2"/>
    <child link="planar3_link_3"/>
    <origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="100" velocity="10"/>
  </joint>
  <joint name="planar3_tip_weld" type="fixed">
    <parent link="planar3_link_3"/>
    <child link="planar3_tip"/>
    <origin xyz="1 0 0"/>
  </joint>
  <transmission name="planar3_transmission_1" type="SimpleTransmission">
    <joint name="planar3_joint_1"/>
    <actuator name="planar3_motor_1">
      <drake:rotor_inertia value="0"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="planar3_transmission_2" type="SimpleTransmission">
    <joint name="planar3_joint_2"/>
    <actuator name="planar3_motor_2">
      <drake:rotor_inertia value="0"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
  <transmission name="planar3_transmission_3" type="SimpleTransmission">
    <joint name="planar3_joint_3"/>
    <actuator name="planar3_motor_3">
      <drake:rotor_inertia value="0"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
</robot>
