<?xml version="1.0"?>
<!-- "my_arm": a small spatial 3-joint arm for examples/acpp_own_arm.py, standing in for a user's own robot.

     Joint 1 turns the column about the vertical z axis; joints 2 (shoulder) and 3 (elbow) turn about the
     horizontal y axis, so gravity does work on them. Link masses 3, 2, 1 kg with their centres of mass
     half-way along each link. The tip frame "my_arm_tip" sits at the end of link 3.

     The motors: Drake adds the reflected rotor inertia  rotor_inertia * gear_ratio^2  to the diagonal of
     the mass matrix of the joint each actuator drives. Drake reads drake:rotor_inertia and
     drake:gear_ratio ONLY inside <transmission><actuator> ... </actuator></transmission>; written under
     <joint> (or directly under <transmission>) they are silently ignored and the plant has no rotor
     inertia at all. Here: 5e-5 * 100^2 = 0.5, 4e-5 * 100^2 = 0.4 and 2e-5 * 100^2 = 0.2 kg m^2.

     acpp_drake.models.add_true_plant(builder, "examples/models/my_arm.urdf") uses these values (the true
     plant); make_control_plant(...) loads the same links with the rotor inertia set to zero (the
     controller's nominal model, whose missing M_m the adaptive law estimates). -->
<robot name="my_arm" xmlns:drake="http://drake.mit.edu">
  <link name="world"/>

  <link name="my_arm_base">
    <visual>
      <origin xyz="0 0 0.05"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
      <material name="my_arm_grey"><color rgba="0.35 0.35 0.38 1"/></material>
    </visual>
  </link>
  <joint name="my_arm_base_weld" type="fixed">
    <parent link="world"/>
    <child link="my_arm_base"/>
  </joint>

  <!-- Link 1: a vertical column of 0.3 m. -->
  <link name="my_arm_link_1">
    <inertial>
      <origin xyz="0 0 0.15"/>
      <mass value="3.0"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.025" iyz="0" izz="0.006"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.06" length="0.3"/></geometry>
      <material name="my_arm_orange"><color rgba="0.95 0.5 0.1 1"/></material>
    </visual>
  </link>
  <joint name="my_arm_joint_1" type="revolute">
    <parent link="my_arm_base"/>
    <child link="my_arm_link_1"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/>
    <limit effort="60" velocity="4"/>
  </joint>

  <!-- Link 2: the upper arm, 0.4 m along its x axis. -->
  <link name="my_arm_link_2">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.028" iyz="0" izz="0.028"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.4"/></geometry>
      <material name="my_arm_blue"><color rgba="0.15 0.45 0.9 1"/></material>
    </visual>
    <visual>
      <geometry><sphere radius="0.065"/></geometry>
      <material name="my_arm_grey"/>
    </visual>
  </link>
  <joint name="my_arm_joint_2" type="revolute">
    <parent link="my_arm_link_1"/>
    <child link="my_arm_link_2"/>
    <origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/>
    <limit effort="60" velocity="4"/>
  </joint>

  <!-- Link 3: the forearm, 0.3 m along its x axis. -->
  <link name="my_arm_link_3">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry>
      <material name="my_arm_green"><color rgba="0.2 0.75 0.3 1"/></material>
    </visual>
    <visual>
      <geometry><sphere radius="0.05"/></geometry>
      <material name="my_arm_grey"/>
    </visual>
  </link>
  <joint name="my_arm_joint_3" type="revolute">
    <parent link="my_arm_link_2"/>
    <child link="my_arm_link_3"/>
    <origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="60" velocity="4"/>
  </joint>

  <link name="my_arm_tip">
    <visual>
      <geometry><sphere radius="0.04"/></geometry>
      <material name="my_arm_red"><color rgba="0.85 0.1 0.1 1"/></material>
    </visual>
  </link>
  <joint name="my_arm_tip_weld" type="fixed">
    <parent link="my_arm_link_3"/>
    <child link="my_arm_tip"/>
    <origin xyz="0.3 0 0"/>
  </joint>

  <!-- One transmission per joint. The rotor inertia [kg m^2] and gear ratio go INSIDE <actuator>. -->
  <transmission name="my_arm_transmission_1" type="SimpleTransmission">
    <joint name="my_arm_joint_1"/>
    <actuator name="my_arm_motor_1">
      <drake:rotor_inertia value="5e-5"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="my_arm_transmission_2" type="SimpleTransmission">
    <joint name="my_arm_joint_2"/>
    <actuator name="my_arm_motor_2">
      <drake:rotor_inertia value="4e-5"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
  <transmission name="my_arm_transmission_3" type="SimpleTransmission">
    <joint name="my_arm_joint_3"/>
    <actuator name="my_arm_motor_3">
      <drake:rotor_inertia value="2e-5"/>
      <drake:gear_ratio value="100"/>
    </actuator>
  </transmission>
</robot>
