<?xml version="1.0"?>
<!-- KUKA LBR4+ (LWR 4+). Kinematics: rtt_lwr frame layout with the A2 offset 0.208 m, identical to the
     DQ Robotics KukaLwr4Robot standard-DH chain (joint signs included). Link inertias: kuka-isir/rtt_lwr
     SolidWorks values before commit 7b97bd5. Rotor inertia and gear ratio: Ott 2008 Tab. A.2 via Drake's
     iiwa7_no_collision.sdf (acpp_drake.models.ACTUATOR_SETS["lbr4p"]["ott2008"]). Visual geometry is a simple
     cylinder per link. -->
<robot name="lbr4p" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>
  <joint name="lbr4p_base_weld" type="fixed">
    <parent link="world"/>
    <child link="lbr4p_link_0"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="lbr4p_link_0">
    <inertial>
      <origin xyz="-0.00064 0 0.04823" rpy="0 0 0"/>
      <mass value="1.2103"/>
      <inertia ixx="0.0026256" ixy="0" ixz="0" iyy="0.0028072" iyz="0.0" izz="0.00307"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05100" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.10200"/></geometry>
      <material name="m0"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.10200" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="j0"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_1">
    <inertial>
      <origin xyz="0 0.023327 0.118146" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.015608" ixy="0" ixz="0" iyy="0.015347" iyz="0.0031917" izz="0.0044074"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10400" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.20800"/></geometry>
      <material name="m1"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.20800" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="j1"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_2">
    <inertial>
      <origin xyz="0 -0.032746 0.073656" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.014235" ixy="0" ixz="0" iyy="0.014132" iyz="0.0022809" izz="0.0042479"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.19150"/></geometry>
      <material name="m2"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.19150" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
      <material name="j2"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_3">
    <inertial>
      <origin xyz="0 -0.02333 0.11815" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.01561" ixy="0" ixz="0" iyy="0.015348" iyz="-0.0031922" izz="0.0044071"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.10425" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.20850"/></geometry>
      <material name="m3"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.20850" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="j3"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_4">
    <inertial>
      <origin xyz="0 0.032744 0.073659" rpy="0 0 0"/>
      <mass value="2.3034"/>
      <inertia ixx="0.014234" ixy="0" ixz="0" iyy="0.014132" iyz="-0.0022806" izz="0.0042482"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09575" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.19150"/></geometry>
      <material name="m4"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.19150" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="j4"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_5">
    <inertial>
      <origin xyz="0 0.020775 0.086205" rpy="0 0 0"/>
      <mass value="1.6006"/>
      <inertia ixx="0.0088081" ixy="0" ixz="0" iyy="0.0081352" iyz="0.0026144" izz="0.0035971"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.09925" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.19850"/></geometry>
      <material name="m5"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.19850" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="j5"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_6">
    <inertial>
      <origin xyz="0 -0.0045175 -0.0029532" rpy="0 0 0"/>
      <mass value="1.493"/>
      <inertia ixx="0.0029854" ixy="0" ixz="0" iyy="0.0029983" iyz="-2.5e-05" izz="0.0032363"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03900" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.07800"/></geometry>
      <material name="m6"><color rgba="0.9 0.45 0.1 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.07800" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="j6"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
  </link>
  <link name="lbr4p_link_7">
    <inertial>
      <origin xyz="0 0 -0.015815" rpy="0 0 0"/>
      <mass value="0.10869"/>
      <inertia ixx="4.1791e-05" ixy="0" ixz="0" iyy="4.1791e-05" iyz="0.0" izz="7.0076e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.02"/></geometry>
      <material name="flange"><color rgba="0.2 0.2 0.2 1"/></material>
    </visual>
  </link>
  <joint name="lbr4p_joint_1" type="revolute">
    <parent link="lbr4p_link_0"/>
    <child link="lbr4p_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="176" velocity="1.919862"/>
  </joint>
  <joint name="lbr4p_joint_2" type="revolute">
    <parent link="lbr4p_link_1"/>
    <child link="lbr4p_link_2"/>
    <origin xyz="0 0 0.208" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="176" velocity="1.919862"/>
  </joint>
  <joint name="lbr4p_joint_3" type="revolute">
    <parent link="lbr4p_link_2"/>
    <child link="lbr4p_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="2.234021"/>
  </joint>
  <joint name="lbr4p_joint_4" type="revolute">
    <parent link="lbr4p_link_3"/>
    <child link="lbr4p_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="100" velocity="2.234021"/>
  </joint>
  <joint name="lbr4p_joint_5" type="revolute">
    <parent link="lbr4p_link_4"/>
    <child link="lbr4p_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="100" velocity="3.560472"/>
  </joint>
  <joint name="lbr4p_joint_6" type="revolute">
    <parent link="lbr4p_link_5"/>
    <child link="lbr4p_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="38" velocity="3.211406"/>
  </joint>
  <joint name="lbr4p_joint_7" type="revolute">
    <parent link="lbr4p_link_6"/>
    <child link="lbr4p_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="38" velocity="3.211406"/>
  </joint>
  <transmission name="lbr4p_transmission_1" type="SimpleTransmission">
    <joint name="lbr4p_joint_1"/>
    <actuator name="lbr4p_motor_1">
      <drake:rotor_inertia value="7.171875e-05"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_2" type="SimpleTransmission">
    <joint name="lbr4p_joint_2"/>
    <actuator name="lbr4p_motor_2">
      <drake:rotor_inertia value="0.0001737109"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_3" type="SimpleTransmission">
    <joint name="lbr4p_joint_3"/>
    <actuator name="lbr4p_motor_3">
      <drake:rotor_inertia value="0.0001266406"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_4" type="SimpleTransmission">
    <joint name="lbr4p_joint_4"/>
    <actuator name="lbr4p_motor_4">
      <drake:rotor_inertia value="7.09765e-05"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_5" type="SimpleTransmission">
    <joint name="lbr4p_joint_5"/>
    <actuator name="lbr4p_motor_5">
      <drake:rotor_inertia value="5.4375e-05"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_6" type="SimpleTransmission">
    <joint name="lbr4p_joint_6"/>
    <actuator name="lbr4p_motor_6">
      <drake:rotor_inertia value="5.4765e-05"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
  <transmission name="lbr4p_transmission_7" type="SimpleTransmission">
    <joint name="lbr4p_joint_7"/>
    <actuator name="lbr4p_motor_7">
      <drake:rotor_inertia value="5.4375e-05"/>
      <drake:gear_ratio value="160"/>
    </actuator>
  </transmission>
</robot>
