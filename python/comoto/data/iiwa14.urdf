<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, comoto's built-in model.

  Kinematics from the published data sheet of the arm (link lengths 0.36, 0.42, 0.40 and 0.126 m,
  axis directions, joint ranges and maximum speeds); joint and link names follow the common
  industrial ROS convention (joint_a1..joint_a7, base_link, link_1..link_7, tool0). The 0.43624 mm
  offsets on joints a2 and a4 are the ones of that convention and cancel at the wrist.

  Collision geometry is one capsule per link, sized to enclose the arm's housing with a few
  millimetres to spare. Capsule length is the distance between the centres of its end caps,
  measured along the z axis of its origin frame.
-->
<robot name="lbr_iiwa_14_r820">
  <link name="base_link">
    <collision>
      <origin xyz="-0.0025 0 0.07" rpy="0 1.570796326794897 0"/>
      <geometry><capsule radius="0.142" length="0.055"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <collision>
      <origin xyz="0 -0.0165 0.2665" rpy="0.141897 0 0"/>
      <geometry><capsule radius="0.093" length="0.1909"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <collision>
      <origin xyz="0 0.0203 0.072" rpy="-2.886834 0 0"/>
      <geometry><capsule radius="0.097" length="0.1488"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <collision>
      <origin xyz="0 0.0195 0.332" rpy="-0.218067 0 0"/>
      <geometry><capsule radius="0.082" length="0.1803"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <collision>
      <origin xyz="0 -0.022 0.0775" rpy="-0.215935 0 0"/>
      <geometry><capsule radius="0.082" length="0.1587"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <collision>
      <origin xyz="0 -0.0335 0.295" rpy="0.367559 0 0"/>
      <geometry><capsule radius="0.075" length="0.1865"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <collision>
      <origin xyz="0 -0.0025 -0.0045" rpy="3.059808 0 0"/>
      <geometry><capsule radius="0.080" length="0.0612"/></geometry>
    </collision>
  </link>
  <link name="link_7">
    <collision>
      <origin xyz="0 0.006 0.089" rpy="-0.876058 0 0"/>
      <geometry><capsule radius="0.057" length="0.0156"/></geometry>
    </collision>
  </link>
  <link name="tool0"/>

  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9668" upper="2.9668" effort="320" velocity="1.4834"/>
  </joint>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="-0.00043624 0 0.36" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0942" upper="2.0942" effort="320" velocity="1.4834"/>
  </joint>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9668" upper="2.9668" effort="176" velocity="1.7452"/>
  </joint>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0.00043624 0 0.42" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0942" upper="2.0942" effort="176" velocity="1.3089"/>
  </joint>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9668" upper="2.9668" effort="110" velocity="2.2688"/>
  </joint>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0942" upper="2.0942" effort="40" velocity="2.3560"/>
  </joint>
  <joint name="joint_a7" type="revolute">
    <parent link="link_6"/>
    <child link="link_7"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0541" upper="3.0541" effort="40" velocity="2.3560"/>
  </joint>
  <joint name="joint_a7-tool0" type="fixed">
    <parent link="link_7"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
  </joint>
</robot>
