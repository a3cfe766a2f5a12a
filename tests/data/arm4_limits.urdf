<?xml version="1.0"?>
<!-- A test arm for "your arm through every program": 4 revolute joints in space (axes z, y, y, x) with
     position limits of different widths, a light wrist (joint 4's links 1e-3 kg m^2 about its axis, its rotor 0.2)
     and a massless tool frame welded at the tip. No program ships a setting for it: each derives its start, target,
     trajectory and estimates from this file alone. -->
<robot name="arm4" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="arm4_base"/>
  <joint name="arm4_weld" type="fixed"><parent link="world"/><child link="arm4_base"/></joint>
  <link name="arm4_link_1">
    <inertial><origin xyz="0.0 0.01 0.12"/><mass value="2.5"/>
      <inertia ixx="0.03" ixy="0.0" ixz="0.001" iyy="0.03" iyz="0.0" izz="0.01"/></inertial>
  </link>
  <link name="arm4_link_2">
    <inertial><origin xyz="0.15 0.0 0.0"/><mass value="2.0"/>
      <inertia ixx="0.004" ixy="0.0" ixz="0.0" iyy="0.02" iyz="0.0" izz="0.02"/></inertial>
  </link>
  <link name="arm4_link_3">
    <inertial><origin xyz="0.12 0.0 0.01"/><mass value="1.2"/>
      <inertia ixx="0.002" ixy="0.0" ixz="0.0" iyy="0.008" iyz="0.0" izz="0.008"/></inertial>
  </link>
  <link name="arm4_link_4">
    <inertial><origin xyz="0.04 0.0 0.0"/><mass value="0.5"/>
      <inertia ixx="0.0005" ixy="0.0" ixz="0.0" iyy="0.0008" iyz="0.0" izz="0.0008"/></inertial>
  </link>
  <link name="arm4_tool"/>
  <joint name="arm4_joint_1" type="revolute"><parent link="arm4_base"/><child link="arm4_link_1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="80" velocity="3"/></joint>
  <joint name="arm4_joint_2" type="revolute"><parent link="arm4_link_1"/><child link="arm4_link_2"/>
    <origin xyz="0 0 0.25"/><axis xyz="0 1 0"/><limit lower="-1.8" upper="1.2" effort="80" velocity="3"/></joint>
  <joint name="arm4_joint_3" type="revolute"><parent link="arm4_link_2"/><child link="arm4_link_3"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-2.0" upper="2.0" effort="50" velocity="3"/></joint>
  <joint name="arm4_joint_4" type="revolute"><parent link="arm4_link_3"/><child link="arm4_link_4"/>
    <origin xyz="0.25 0 0"/><axis xyz="1 0 0"/><limit lower="-3.0" upper="3.0" effort="20" velocity="4"/></joint>
  <joint name="arm4_tool_weld" type="fixed"><parent link="arm4_link_4"/><child link="arm4_tool"/>
    <origin xyz="0.08 0 0"/></joint>
  <transmission name="arm4_t1" type="SimpleTransmission"><joint name="arm4_joint_1"/>
    <actuator name="arm4_motor_1"><drake:rotor_inertia value="4e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
  <transmission name="arm4_t2" type="SimpleTransmission"><joint name="arm4_joint_2"/>
    <actuator name="arm4_motor_2"><drake:rotor_inertia value="4e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
  <transmission name="arm4_t3" type="SimpleTransmission"><joint name="arm4_joint_3"/>
    <actuator name="arm4_motor_3"><drake:rotor_inertia value="2e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
  <transmission name="arm4_t4" type="SimpleTransmission"><joint name="arm4_joint_4"/>
    <actuator name="arm4_motor_4"><drake:rotor_inertia value="2e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
</robot>
