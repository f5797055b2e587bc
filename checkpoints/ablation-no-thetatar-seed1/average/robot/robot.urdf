<?xml version="1.0"?>
<!-- Dual-arm SRS robot of SPEC section 3 (see models/README.md). x forward, y left, z up; SI units.
     Zero pose: both arms hanging straight down. Collision cylinders are read as capsules.
     Joint limits: the paper's lab arm (its authors' code), mapped into this zero pose and these
     axes: joints 1, 3, 5, 7 turn without end (±180° with wrap-around there), joint 2 −30°…210°,
     joint 4 5°…175° (5° from the straight arm), joint 6 ±130°. dual_arm_iiwa.urdf is the same
     robot with iiwa-like limits. -->
<robot name="dual_arm_srs">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0.7" rpy="0 0 0"/>
      <mass value="20.0"/>
      <inertia ixx="1.1167" ixy="0" ixz="0" iyy="1.1167" iyz="0" izz="0.1"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 0.7" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.1" length="0.8"/></geometry>
    </collision>
  </link>

  <!-- right arm (y < 0) -->
  <joint name="right_j1" type="continuous">
    <parent link="body"/>
    <child link="right_shoulder"/>
    <origin xyz="0.0 -0.25 1.0" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="176" velocity="1.71"/>
  </joint>
  <joint name="right_j2" type="revolute">
    <parent link="right_shoulder"/>
    <child link="right_shoulder_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit lower="-0.5235987756" upper="3.6651914292" effort="176" velocity="1.71"/>
  </joint>
  <joint name="right_j3" type="continuous">
    <parent link="right_shoulder_2"/>
    <child link="right_upper_arm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="110" velocity="1.75"/>
  </joint>
  <joint name="right_j4" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_forearm"/>
    <origin xyz="0.0 0.0 -0.29" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="0.0872664626" upper="3.0543261910" effort="110" velocity="2.27"/>
  </joint>
  <joint name="right_j5" type="continuous">
    <parent link="right_forearm"/>
    <child link="right_wrist_1"/>
    <origin xyz="0.0 0.0 -0.27" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="110" velocity="2.44"/>
  </joint>
  <joint name="right_j6" type="revolute">
    <parent link="right_wrist_1"/>
    <child link="right_wrist_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="-2.2689280276" upper="2.2689280276" effort="40" velocity="3.14"/>
  </joint>
  <joint name="right_j7" type="continuous">
    <parent link="right_wrist_2"/>
    <child link="right_end"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="40" velocity="3.14"/>
  </joint>
  <link name="right_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.00245" ixy="0" ixz="0" iyy="0.00245" iyz="0" izz="0.0049"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.075 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="right_shoulder_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0197708" ixy="0" ixz="0" iyy="0.0197708" iyz="0" izz="0.0045"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.145" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.29"/></geometry>
    </collision>
  </link>
  <link name="right_forearm">
    <inertial>
      <origin xyz="0 0 -0.135" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01005" ixy="0" ixz="0" iyy="0.01005" iyz="0" izz="0.001875"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.135" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.05" length="0.27"/></geometry>
    </collision>
  </link>
  <link name="right_wrist_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <link name="right_wrist_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <link name="right_end">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0004"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.12" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.04" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="right_tool_joint" type="fixed">
    <parent link="right_end"/>
    <child link="right_tool"/>
    <origin xyz="0 0 -0.24" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="right_tool"/>

  <!-- left arm (y > 0) -->
  <joint name="left_j1" type="continuous">
    <parent link="body"/>
    <child link="left_shoulder"/>
    <origin xyz="0.0 0.25 1.0" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="176" velocity="1.71"/>
  </joint>
  <joint name="left_j2" type="revolute">
    <parent link="left_shoulder"/>
    <child link="left_shoulder_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-0.5235987756" upper="3.6651914292" effort="176" velocity="1.71"/>
  </joint>
  <joint name="left_j3" type="continuous">
    <parent link="left_shoulder_2"/>
    <child link="left_upper_arm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="110" velocity="1.75"/>
  </joint>
  <joint name="left_j4" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_forearm"/>
    <origin xyz="0.0 0.0 -0.29" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="0.0872664626" upper="3.0543261910" effort="110" velocity="2.27"/>
  </joint>
  <joint name="left_j5" type="continuous">
    <parent link="left_forearm"/>
    <child link="left_wrist_1"/>
    <origin xyz="0.0 0.0 -0.27" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="110" velocity="2.44"/>
  </joint>
  <joint name="left_j6" type="revolute">
    <parent link="left_wrist_1"/>
    <child link="left_wrist_2"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="-2.2689280276" upper="2.2689280276" effort="40" velocity="3.14"/>
  </joint>
  <joint name="left_j7" type="continuous">
    <parent link="left_wrist_2"/>
    <child link="left_end"/>
    <origin xyz="0.0 0.0 0.0" rpy="0 0 0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="40" velocity="3.14"/>
  </joint>
  <link name="left_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.00245" ixy="0" ixz="0" iyy="0.00245" iyz="0" izz="0.0049"/>
    </inertial>
    <collision>
      <origin xyz="0.0 -0.075 0.0" rpy="1.5707963267948966 0.0 0.0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="left_shoulder_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0009" ixy="0" ixz="0" iyy="0.0009" iyz="0" izz="0.0018"/>
    </inertial>
  </link>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0 0 -0.145" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0197708" ixy="0" ixz="0" iyy="0.0197708" iyz="0" izz="0.0045"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.145" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.06" length="0.29"/></geometry>
    </collision>
  </link>
  <link name="left_forearm">
    <inertial>
      <origin xyz="0 0 -0.135" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01005" ixy="0" ixz="0" iyy="0.01005" iyz="0" izz="0.001875"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.135" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.05" length="0.27"/></geometry>
    </collision>
  </link>
  <link name="left_wrist_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <link name="left_wrist_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0004"/>
    </inertial>
  </link>
  <link name="left_end">
    <inertial>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0004"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.12" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.04" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="left_tool_joint" type="fixed">
    <parent link="left_end"/>
    <child link="left_tool"/>
    <origin xyz="0 0 -0.24" rpy="3.141592653589793 0 0"/>
  </joint>
  <link name="left_tool"/>
</robot>
