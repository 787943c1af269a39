<?xml version="1.0"?>
<!--
  ABB IRB 120 (3 kg / 0.58 m) kinematic description for vilc.

  Link frames and joint conventions follow the ROS-Industrial ABB support
  package (base_link, link_1 ... link_6, tool0 with z out of the flange);
  dimensions and limits are the product specification's: base to axis 2
  290 mm, upper arm 270 mm, axis-3 offset 70 mm, forearm 302 mm, wrist centre
  to flange 72 mm; joint ranges and maximum speeds of the product data sheet
  (165/110/+70..-110/160/120/400 deg; 250/250/250/320/320/420 deg/s).
  The geometry below is simple primitives for visualisation only.
-->
<robot name="abb_irb120">
  <link name="base_link">
    <visual><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.09" length="0.16"/></geometry></visual>
  </link>
  <link name="link_1">
    <visual><origin xyz="0 0 0.22"/><geometry><cylinder radius="0.07" length="0.14"/></geometry></visual>
  </link>
  <link name="link_2">
    <visual><origin xyz="0 0 0.135"/><geometry><box size="0.08 0.10 0.27"/></geometry></visual>
  </link>
  <link name="link_3">
    <visual><origin xyz="0 0 0.035"/><geometry><box size="0.10 0.10 0.10"/></geometry></visual>
  </link>
  <link name="link_4">
    <visual><origin xyz="0.15 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.04" length="0.30"/></geometry></visual>
  </link>
  <link name="link_5">
    <visual><geometry><sphere radius="0.035"/></geometry></visual>
  </link>
  <link name="link_6">
    <visual><origin xyz="0.005 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.02" length="0.01"/></geometry></visual>
  </link>
  <link name="tool0"/>
  <link name="base"/>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8797932657906435" upper="2.8797932657906435" effort="100" velocity="4.363323129985824"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 0 0.29" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9198621771937625" upper="1.9198621771937625" effort="100" velocity="4.363323129985824"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0.27" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.9198621771937625" upper="1.2217304763960306" effort="100" velocity="4.363323129985824"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.07" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.792526803190927" upper="2.792526803190927" effort="100" velocity="5.585053606381854"/>
  </joint>
  <joint name="joint_5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.302 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="5.585053606381854"/>
  </joint>
  <joint name="joint_6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.072 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.981317007977318" upper="6.981317007977318" effort="100" velocity="7.3303828583761845"/>
  </joint>
  <joint name="joint_6-tool0" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <!-- ROS-I 'base' frame: the robot controller's base coordinate system (= base_link here). -->
  <joint name="base_link-base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
