<?xml version="1.0"?>
<!-- A test arm unlike the LBR4+: 3 DoF in space (axes z, y, y), gravity doing work, CoMs off the axes,
     non-zero products of inertia, and transmissions declared out of joint order, so that the actuation
     matrix is a permutation rather than the identity. -->
<robot name="arm3" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <link name="arm3_base"/>
  <joint name="arm3_weld" type="fixed"><parent link="world"/><child link="arm3_base"/></joint>
  <link name="arm3_link_1">
    <inertial><origin xyz="0.01 0.02 0.15"/><mass value="3.0"/>
      <inertia ixx="0.04" ixy="0.001" ixz="0.002" iyy="0.05" iyz="-0.003" izz="0.02"/></inertial>
  </link>
  <link name="arm3_link_2">
    <inertial><origin xyz="0.2 0.01 0.0"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="-0.002" ixz="0.001" iyy="0.03" iyz="0.0" izz="0.03"/></inertial>
  </link>
  <link name="arm3_link_3">
    <inertial><origin xyz="0.15 -0.01 0.02"/><mass value="1.0"/>
      <inertia ixx="0.005" ixy="0.0" ixz="0.0005" iyy="0.012" iyz="0.0" izz="0.011"/></inertial>
  </link>
  <joint name="arm3_joint_1" type="revolute"><parent link="arm3_base"/><child link="arm3_link_1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit effort="100" velocity="5"/></joint>
  <joint name="arm3_joint_2" type="revolute"><parent link="arm3_link_1"/><child link="arm3_link_2"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit effort="100" velocity="5"/></joint>
  <joint name="arm3_joint_3" type="revolute"><parent link="arm3_link_2"/><child link="arm3_link_3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit effort="100" velocity="5"/></joint>
  <transmission name="arm3_t3" type="SimpleTransmission"><joint name="arm3_joint_3"/>
    <actuator name="arm3_motor_3"><drake:rotor_inertia value="2e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
  <transmission name="arm3_t1" type="SimpleTransmission"><joint name="arm3_joint_1"/>
    <actuator name="arm3_motor_1"><drake:rotor_inertia value="5e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
  <transmission name="arm3_t2" type="SimpleTransmission"><joint name="arm3_joint_2"/>
    <actuator name="arm3_motor_2"><drake:rotor_inertia value="4e-5"/><drake:gear_ratio value="100"/></actuator></transmission>
</robot>
