<?xml version="1.0"?>
<!-- Test fixture: a dual-arm SRS robot with skewed axes, joint zero offsets and rotated mountings.
     Not a real robot: it exercises the URDF-driven (Paden-Kahan) IK away from any DH layout. -->
<robot name="srs_skewed_test">
  <link name="base">
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.9"/></geometry>
    </collision>
  </link>
  <joint name="right_mount" type="fixed">
    <parent link="base"/>
    <child link="right_mount_link"/>
    <origin xyz="0.05 -0.3 0.9" rpy="0.4 -0.3 0.8"/>
  </joint>
  <link name="right_mount_link"/>
  <joint name="right_a1" type="revolute">
    <parent link="right_mount_link"/>
    <child link="right_l1"/>
    <origin xyz="0.1 0.02 -0.05" rpy="0.2 0.1 -0.3"/>
    <axis xyz="0.3 0.1 0.95"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a2" type="revolute">
    <parent link="right_l1"/>
    <child link="right_l2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.5 -0.2 0.1"/>
    <axis xyz="1.0 0.2 -0.1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a3" type="revolute">
    <parent link="right_l2"/>
    <child link="right_l3"/>
    <origin xyz="0.0 0.0 0.0" rpy="-0.3 0.6 0.2"/>
    <axis xyz="0.1 -0.2 1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a4" type="revolute">
    <parent link="right_l3"/>
    <child link="right_l4"/>
    <origin xyz="0.02 0.01 0.33" rpy="0.3 0.2 -0.4"/>
    <axis xyz="0.9 0.3 0.1"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a5" type="revolute">
    <parent link="right_l4"/>
    <child link="right_l5"/>
    <origin xyz="0.01 -0.02 0.3" rpy="0.1 -0.5 0.3"/>
    <axis xyz="0.2 0.1 1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a6" type="revolute">
    <parent link="right_l5"/>
    <child link="right_l6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.7 0.1 -0.2"/>
    <axis xyz="0.1 1.0 0.3"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="right_a7" type="revolute">
    <parent link="right_l6"/>
    <child link="right_end"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.2 0.3 0.4"/>
    <axis xyz="-0.2 0.1 1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <link name="right_l1">
    <collision>
      <origin xyz="0.01 0.0 -0.03" rpy="0.2 0.1 0.0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="right_l2">
  </link>
  <link name="right_l3">
    <collision>
      <origin xyz="0.0 0.01 0.16" rpy="0.05 -0.02 0.0"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <link name="right_l4">
    <collision>
      <origin xyz="0.0 0.0 0.15" rpy="0.1 0.0 0.1"/>
      <geometry><cylinder radius="0.045" length="0.28"/></geometry>
    </collision>
  </link>
  <link name="right_l5">
  </link>
  <link name="right_l6">
  </link>
  <link name="right_end">
    <collision>
      <origin xyz="0.01 0.0 0.07" rpy="0.0 0.1 0.0"/>
      <geometry><cylinder radius="0.035" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="right_tool_joint" type="fixed">
    <parent link="right_end"/>
    <child link="right_tool"/>
    <origin xyz="0.03 -0.02 0.15" rpy="0.5 0.5 -1.0"/>
  </joint>
  <link name="right_tool"/>
  <joint name="left_mount" type="fixed">
    <parent link="base"/>
    <child link="left_mount_link"/>
    <origin xyz="-0.02 0.32 1.0" rpy="-1.2 0.5 2.4"/>
  </joint>
  <link name="left_mount_link"/>
  <joint name="left_a1" type="revolute">
    <parent link="left_mount_link"/>
    <child link="left_l1"/>
    <origin xyz="0.0 -0.03 0.04" rpy="-0.1 0.3 0.2"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a2" type="revolute">
    <parent link="left_l1"/>
    <child link="left_l2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a3" type="revolute">
    <parent link="left_l2"/>
    <child link="left_l3"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.1 -0.4 0.3"/>
    <axis xyz="0.0 0.3 -1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a4" type="revolute">
    <parent link="left_l3"/>
    <child link="left_l4"/>
    <origin xyz="-0.01 0.02 0.28" rpy="0.0 0.0 0.6"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a5" type="revolute">
    <parent link="left_l4"/>
    <child link="left_l5"/>
    <origin xyz="0.0 0.01 0.26" rpy="-0.2 0.1 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a6" type="revolute">
    <parent link="left_l5"/>
    <child link="left_l6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.3 0.0"/>
    <axis xyz="1.0 0.0 0.2"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <joint name="left_a7" type="revolute">
    <parent link="left_l6"/>
    <child link="left_end"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9" upper="2.9" effort="50" velocity="2"/>
  </joint>
  <link name="left_l1">
    <collision>
      <origin xyz="0.01 0.0 -0.03" rpy="0.2 0.1 0.0"/>
      <geometry><cylinder radius="0.06" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="left_l2">
  </link>
  <link name="left_l3">
    <collision>
      <origin xyz="0.0 0.01 0.16" rpy="0.05 -0.02 0.0"/>
      <geometry><cylinder radius="0.05" length="0.3"/></geometry>
    </collision>
  </link>
  <link name="left_l4">
    <collision>
      <origin xyz="0.0 0.0 0.15" rpy="0.1 0.0 0.1"/>
      <geometry><cylinder radius="0.045" length="0.28"/></geometry>
    </collision>
  </link>
  <link name="left_l5">
  </link>
  <link name="left_l6">
  </link>
  <link name="left_end">
    <collision>
      <origin xyz="0.01 0.0 0.07" rpy="0.0 0.1 0.0"/>
      <geometry><cylinder radius="0.035" length="0.14"/></geometry>
    </collision>
  </link>
  <joint name="left_tool_joint" type="fixed">
    <parent link="left_end"/>
    <child link="left_tool"/>
    <origin xyz="0.03 -0.02 0.15" rpy="0.5 0.5 -1.0"/>
  </joint>
  <link name="left_tool"/>
</robot>
