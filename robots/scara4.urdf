<?xml version="1.0"?>
<!-- scara4: RRPR SCARA. joint1/joint2 revolute about vertical z (link 1 = 0.35 m, link 2 = 0.3 m along x),
     joint3 prismatic along +z (q3 in [-0.2, 0] m; negative = quill down), joint4 revolute tool roll about z.
     Gravity along -z of base_link. Inertial parameters are plausible estimates, not vendor data. -->
<robot name="scara4">
  <!-- fixed base column (root) -->
  <link name="base_link">
    <inertial>
      <origin xyz="0.01 0 0.2" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.19" ixy="0" ixz="0" iyy="0.19" iyz="0" izz="0.06"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.617994" upper="2.617994" effort="100" velocity="6"/>
    <dynamics damping="1" friction="3"/>
  </joint>
  <!-- link1: inner arm, 0.35 m along +x1 (J1 to J2), J2 motor at the distal end -->
  <link name="link1">
    <inertial>
      <origin xyz="0.15 0.004 0.03" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0162667" ixy="0.0005" ixz="0.002" iyy="0.141667" iyz="0" izz="0.1446"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.35 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.530727" upper="2.530727" effort="50" velocity="7"/>
    <dynamics damping="0.6" friction="2"/>
  </joint>
  <!-- link2: outer arm, 0.3 m along +x2 (J2 to quill), J3/J4 drives near the distal end -->
  <link name="link2">
    <inertial>
      <origin xyz="0.14 0.003 -0.02" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0101667" ixy="0.0003" ixz="-0.001" iyy="0.0726667" iyz="0" izz="0.0708333"/>
    </inertial>
  </link>
  <joint name="joint3" type="prismatic">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.200000" upper="0.000000" effort="200" velocity="1.5"/>
    <dynamics damping="20" friction="15"/>
  </joint>
  <!-- link3: ball-screw/spline quill (moves with q3), centred on the J3/J4 axis; tool roll joint at its lower end -->
  <link name="link3">
    <inertial>
      <origin xyz="0.002 0.001 0.02" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0153665" ixy="0" ixz="0" iyy="0.0153665" iyz="0" izz="0.000108"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185" upper="6.283185" effort="10" velocity="20"/>
    <dynamics damping="0.05" friction="0.3"/>
  </joint>
  <!-- link4: tool flange (roll about z) -->
  <link name="link4">
    <inertial>
      <origin xyz="0.01 0.005 -0.03" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.000216667" ixy="0" ixz="5e-05" iyy="0.000216667" iyz="0" izz="0.000225"/>
    </inertial>
  </link>
</robot>
