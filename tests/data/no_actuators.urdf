<?xml version="1.0"?>
<!-- Two revolute joints, only the first actuated: a plant that is not fully actuated. -->
<robot name="under">
  <link name="world"/>
  <link name="under_link_1"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <link name="under_link_2"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
  <joint name="under_joint_1" type="revolute"><parent link="world"/><child link="under_link_1"/><axis xyz="0 0 1"/><limit effort="10" velocity="5"/></joint>
  <joint name="under_joint_2" type="revolute"><parent link="under_link_1"/><child link="under_link_2"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit effort="10" velocity="5"/></joint>
  <transmission name="under_t1" type="SimpleTransmission"><joint name="under_joint_1"/><actuator name="under_motor_1"/></transmission>
</robot>
