<?xml version="1.0"?>
<!-- co605: 6R collaborative arm with HSR-CO605 kinematics.
     Modified (Craig) DH, T_{i-1,i} = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i):
       alpha_{i-1} = [0, -pi/2, 0, +pi/2, -pi/2, +pi/2]
       a_{i-1}     = [0, 0, 0.4, 0, 0, 0] m
       d_i         = [0.3, 0, 0, 0.4, 0, 0.205] m, no joint offsets
     Each child link frame i IS DH frame i (joint origin xyz = (a, -d sin(alpha), d cos(alpha)),
     rpy = (alpha, 0, 0), axis z). Frame 6 is at the flange. Gravity along -z of base_link.
     Inertial parameters are plausible estimates (solid cylinder formulas), not vendor data. -->
<robot name="co605">
  <!-- fixed base (root) -->
  <link name="base_link">
    <inertial>
      <origin xyz="0.005 0 0.07" rpy="0 0 0"/>
      <mass value="4.4"/>
      <inertia ixx="0.01529" ixy="0" ixz="0" iyy="0.01529" iyz="0" izz="0.01408"/>
    </inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="150" velocity="2"/>
    <dynamics damping="2" friction="5"/>
  </joint>
  <!-- link1: rotating column below the shoulder (frame 1 at z=0.3, on the J2 axis); J2 motor housing offset along +y1 (= J2 axis) -->
  <link name="link1">
    <inertial>
      <origin xyz="0.004 0.028 -0.075" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0262917" ixy="0" ixz="0" iyy="0.0262917" iyz="0.0004" izz="0.01225"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054326" upper="0.000000" effort="150" velocity="2"/>
    <dynamics damping="2.5" friction="5.5"/>
  </joint>
  <!-- link2: 0.4 m upper arm along +x2 (shoulder to elbow), offset along the J2/J3 axis z2 -->
  <link name="link2">
    <inertial>
      <origin xyz="0.19 0.004 0.035" rpy="0 0 0"/>
      <mass value="7"/>
      <inertia ixx="0.0126" ixy="0" ixz="0.0025" iyy="0.119233" iyz="0" izz="0.119233"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.523599" upper="4.014257" effort="80" velocity="4.1"/>
    <dynamics damping="1.5" friction="3.5"/>
  </joint>
  <!-- link3: elbow housing + proximal forearm; the forearm runs along -y3 towards the wrist (d4 = 0.4) -->
  <link name="link3">
    <inertial>
      <origin xyz="0.005 -0.11 0.02" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0219042" ixy="0" ixz="0" iyy="0.004375" iyz="-0.0008" izz="0.0219042"/>
    </inertial>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0 -0.4 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054326" upper="3.054326" effort="28" velocity="4.1"/>
    <dynamics damping="0.8" friction="2"/>
  </joint>
  <!-- link4: distal forearm tube (along -z4, back towards the elbow) + J5 drive at the wrist -->
  <link name="link4">
    <inertial>
      <origin xyz="0.004 0.012 -0.09" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0110833" ixy="0" ixz="0" iyy="0.0110833" iyz="-0.0003" izz="0.002"/>
    </inertial>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.094395" upper="2.094395" effort="28" velocity="4.1"/>
    <dynamics damping="0.7" friction="1.8"/>
  </joint>
  <!-- link5: wrist housing extending along -y5 towards the flange (d6 = 0.205 along z6 = -y5) -->
  <link name="link5">
    <inertial>
      <origin xyz="0.003 -0.045 0.008" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0032" ixy="0" ixz="0" iyy="0.0016" iyz="0.0001" izz="0.0032"/>
    </inertial>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 -0.205 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054326" upper="3.054326" effort="28" velocity="4.1"/>
    <dynamics damping="0.5" friction="1.2"/>
  </joint>
  <!-- link6: J6 output + flange, material just behind the flange (frame 6 is at the flange face) -->
  <link name="link6">
    <inertial>
      <origin xyz="0.002 0.001 -0.028" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000365" ixy="0" ixz="0" iyy="0.000365" iyz="0" izz="0.00048"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- tool flange frame, coincident with link6 (DH frame 6); no inertia -->
  <link name="flange">
  </link>
</robot>
