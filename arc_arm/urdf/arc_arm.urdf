<?xml version='1.0' encoding='ASCII'?>
<robot name="arc_arm">
  <link name="world"/>
  <link name="base_link">
    <inertial>
      <origin xyz="0.0 0.0 0.006" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.00036" ixy="0.0" ixz="0.0" iyy="0.00036" iyz="0.0" izz="0.00072"/>
    </inertial>
    <visual name="base_link_visual_0">
      <geometry>
        <box size="0.12 0.12 0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.006" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_base">
        <color rgba="0.25 0.25 0.25 1.0"/>
      </material>
    </visual>
    <collision name="base_link_collision_0">
      <geometry>
        <box size="0.12 0.12 0.012"/>
      </geometry>
      <origin xyz="0.0 0.0 0.006" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="base"/>
  <link name="part_01_X5_1">
    <inertial>
      <origin xyz="-0.0142 -0.0031 0.0165" rpy="0.0 -0.0 0.0"/>
      <mass value="0.315"/>
      <inertia ixx="0.00015" ixy="3.41e-05" ixz="1.18e-05" iyy="0.000255" iyz="2.29e-06" izz="0.00035"/>
    </inertial>
    <visual name="part_01_X5_1_visual_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_actuator">
        <color rgba="0.8 0.1 0.1 1.0"/>
      </material>
    </visual>
    <collision name="part_01_X5_1_collision_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="part_01_X5_1_output"/>
  <link name="part_02_X5LightLeft">
    <inertial>
      <origin xyz="0.0 0.0215 0.02" rpy="0.0 -0.0 0.0"/>
      <mass value="0.1"/>
      <inertia ixx="0.000144" ixy="0.0" ixz="0.0" iyy="0.000144" iyz="0.0" izz="0.000144"/>
    </inertial>
    <visual name="part_02_X5LightLeft_visual_0">
      <geometry>
        <box size="0.05 0.068 0.006"/>
      </geometry>
      <origin xyz="0.0 0.0215 0.003" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_bracket">
        <color rgba="0.6 0.6 0.6 1.0"/>
      </material>
    </visual>
    <visual name="part_02_X5LightLeft_visual_1">
      <geometry>
        <box size="0.05 0.006 0.06"/>
      </geometry>
      <origin xyz="0.0 0.04 0.03" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_bracket">
        <color rgba="0.6 0.6 0.6 1.0"/>
      </material>
    </visual>
    <collision name="part_02_X5LightLeft_collision_0">
      <geometry>
        <box size="0.05 0.068 0.006"/>
      </geometry>
      <origin xyz="0.0 0.0215 0.003" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="part_02_X5LightLeft_collision_1">
      <geometry>
        <box size="0.05 0.006 0.06"/>
      </geometry>
      <origin xyz="0.0 0.04 0.03" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="part_03_X8_9">
    <inertial>
      <origin xyz="-0.0145 -0.0031 0.0242" rpy="0.0 -0.0 0.0"/>
      <mass value="0.48"/>
      <inertia ixx="0.000246" ixy="4.44e-05" ixz="2.66e-05" iyy="0.00038" iyz="4.22e-06" izz="0.000463"/>
    </inertial>
    <visual name="part_03_X8_9_visual_0">
      <geometry>
        <box size="0.1096 0.073 0.0451"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.02255" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_actuator">
        <color rgba="0.8 0.1 0.1 1.0"/>
      </material>
    </visual>
    <collision name="part_03_X8_9_collision_0">
      <geometry>
        <box size="0.1096 0.073 0.0451"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.02255" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="part_03_X8_9_output"/>
  <link name="part_04_link_400_180">
    <inertial>
      <origin xyz="0.2 0.0 0.02" rpy="0.0 -0.0 0.0"/>
      <mass value="0.359"/>
      <inertia ixx="9.1904e-05" ixy="0.0" ixz="0.0" iyy="0.004786666667" iyz="0.0" izz="0.004786666667"/>
    </inertial>
    <visual name="part_04_link_400_180_visual_0">
      <geometry>
        <cylinder radius="0.016" length="0.3746"/>
      </geometry>
      <origin xyz="0.2 0.0 0.02" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="armsynth_link">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="part_04_link_400_180_collision_0">
      <geometry>
        <cylinder radius="0.016" length="0.3746"/>
      </geometry>
      <origin xyz="0.2 0.0 0.02" rpy="-0.0 1.5707963267948963 0.0"/>
    </collision>
  </link>
  <link name="part_05_X5_4">
    <inertial>
      <origin xyz="-0.0142 -0.0031 0.0165" rpy="0.0 -0.0 0.0"/>
      <mass value="0.335"/>
      <inertia ixx="0.00015" ixy="3.41e-05" ixz="1.18e-05" iyy="0.000255" iyz="2.29e-06" izz="0.00035"/>
    </inertial>
    <visual name="part_05_X5_4_visual_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_actuator">
        <color rgba="0.8 0.1 0.1 1.0"/>
      </material>
    </visual>
    <collision name="part_05_X5_4_collision_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="part_05_X5_4_output"/>
  <link name="part_06_link_325_90">
    <inertial>
      <origin xyz="0.1625 0.0 0.02" rpy="0.0 -0.0 0.0"/>
      <mass value="0.329"/>
      <inertia ixx="8.4224e-05" ixy="0.0" ixz="0.0" iyy="0.002895885417" iyz="0.0" izz="0.002895885417"/>
    </inertial>
    <visual name="part_06_link_325_90_visual_0">
      <geometry>
        <cylinder radius="0.016" length="0.2996"/>
      </geometry>
      <origin xyz="0.1625 0.0 0.02" rpy="-0.0 1.5707963267948963 0.0"/>
      <material name="armsynth_link">
        <color rgba="0.75 0.75 0.78 1.0"/>
      </material>
    </visual>
    <collision name="part_06_link_325_90_collision_0">
      <geometry>
        <cylinder radius="0.016" length="0.2996"/>
      </geometry>
      <origin xyz="0.1625 0.0 0.02" rpy="-0.0 1.5707963267948963 0.0"/>
    </collision>
  </link>
  <link name="part_07_X5_1">
    <inertial>
      <origin xyz="-0.0142 -0.0031 0.0165" rpy="0.0 -0.0 0.0"/>
      <mass value="0.315"/>
      <inertia ixx="0.00015" ixy="3.41e-05" ixz="1.18e-05" iyy="0.000255" iyz="2.29e-06" izz="0.00035"/>
    </inertial>
    <visual name="part_07_X5_1_visual_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_actuator">
        <color rgba="0.8 0.1 0.1 1.0"/>
      </material>
    </visual>
    <collision name="part_07_X5_1_collision_0">
      <geometry>
        <box size="0.1096 0.073 0.03105"/>
      </geometry>
      <origin xyz="-0.0183 0.0 0.015525" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="part_07_X5_1_output"/>
  <link name="flange"/>
  <link name="tool0"/>
  <link name="end_effector">
    <inertial>
      <origin xyz="0.0 0.0 0.07" rpy="0.0 -0.0 0.0"/>
      <mass value="0.45"/>
      <inertia ixx="0.0009" ixy="0.0" ixz="0.0" iyy="0.0009" iyz="0.0" izz="0.0001"/>
    </inertial>
    <visual name="end_effector_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_end_effector">
        <color rgba="0.2 0.3 0.8 1.0"/>
      </material>
    </visual>
    <visual name="end_effector_visual_1">
      <geometry>
        <mesh filename="package://arc_arm/meshes/welding_torch_0.stl"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="armsynth_end_effector">
        <color rgba="0.2 0.3 0.8 1.0"/>
      </material>
    </visual>
    <collision name="end_effector_collision_0">
      <geometry>
        <cylinder radius="0.025" length="0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
    </collision>
    <collision name="end_effector_collision_1">
      <geometry>
        <mesh filename="package://arc_arm/meshes/welding_torch_0.stl"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    </collision>
  </link>
  <link name="tcp"/>
  <joint name="world_to_base_link" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="base_link_to_base" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0.0 0.0 0.012" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="base_link_to_part_01_X5_1" type="fixed">
    <parent link="base_link"/>
    <child link="part_01_X5_1"/>
    <origin xyz="0.0 0.0 0.012" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="joint_1" type="revolute">
    <parent link="part_01_X5_1"/>
    <child link="part_01_X5_1_output"/>
    <origin xyz="0.0 0.0 0.03105" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="2.5" velocity="9.424777960769" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="part_01_X5_1_output_to_part_02_X5LightLeft" type="fixed">
    <parent link="part_01_X5_1_output"/>
    <child link="part_02_X5LightLeft"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="part_02_X5LightLeft_to_part_03_X8_9" type="fixed">
    <parent link="part_02_X5LightLeft"/>
    <child link="part_03_X8_9"/>
    <origin xyz="0.0 0.043 0.04" rpy="-1.5707963267948968 0.0 0.0"/>
  </joint>
  <joint name="joint_2" type="revolute">
    <parent link="part_03_X8_9"/>
    <child link="part_03_X8_9_output"/>
    <origin xyz="0.0 0.0 0.0451" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="23.0" velocity="4.084070449667" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="part_03_X8_9_output_to_part_04_link_400_180" type="fixed">
    <parent link="part_03_X8_9_output"/>
    <child link="part_04_link_400_180"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="part_04_link_400_180_to_part_05_X5_4" type="fixed">
    <parent link="part_04_link_400_180"/>
    <child link="part_05_X5_4"/>
    <origin xyz="0.4 -0.0 0.0" rpy="3.141592653589793 -0.0 0.0"/>
  </joint>
  <joint name="joint_3" type="revolute">
    <parent link="part_05_X5_4"/>
    <child link="part_05_X5_4_output"/>
    <origin xyz="0.0 0.0 0.03105" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="7.0" velocity="3.351032163829" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="part_05_X5_4_output_to_part_06_link_325_90" type="fixed">
    <parent link="part_05_X5_4_output"/>
    <child link="part_06_link_325_90"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="part_06_link_325_90_to_part_07_X5_1" type="fixed">
    <parent link="part_06_link_325_90"/>
    <child link="part_07_X5_1"/>
    <origin xyz="0.325 -0.02 0.02" rpy="1.5707963267948968 -0.0 0.0"/>
  </joint>
  <joint name="joint_4" type="revolute">
    <parent link="part_07_X5_1"/>
    <child link="part_07_X5_1_output"/>
    <origin xyz="0.0 0.0 0.03105" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="2.5" velocity="9.424777960769" lower="-6.283185307179586" upper="6.283185307179586"/>
  </joint>
  <joint name="part_07_X5_1_output_to_flange" type="fixed">
    <parent link="part_07_X5_1_output"/>
    <child link="flange"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 -1.5707963267948966 0.0"/>
  </joint>
  <joint name="flange_to_tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 1.5707963267948966"/>
  </joint>
  <joint name="tool0_to_end_effector" type="fixed">
    <parent link="tool0"/>
    <child link="end_effector"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="tool0_to_tcp" type="fixed">
    <parent link="tool0"/>
    <child link="tcp"/>
    <origin xyz="0.022961005942 0.0 0.205432771951" rpy="0.0 0.392699081698724 0.0"/>
  </joint>
</robot>
