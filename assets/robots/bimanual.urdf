<?xml version="1.0"?>
<!--
  bimanual.urdf: two Franka Emika Panda arms on a fixed torso (goalgrasp).
  Written by goalgrasp's scripts/make_robot_assets.py (do not edit by hand;
  rerun the script).  No meshes: every collision shape is a primitive.

  Kinematics: Franka Emika Panda, from the PUBLISHED parameters in Franka's
  documentation (FCI "Robot and interface specifications"): modified (Craig)
  Denavit-Hartenberg table
      a     = [0, 0, 0, 0.0825, -0.0825, 0, 0.088, 0]
      d     = [0.333, 0, 0.316, 0, 0.384, 0, 0, 0.107]
      alpha = [0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2, 0]
  converted per joint to <origin xyz="a, -d sin(alpha), d cos(alpha)" rpy="alpha 0 0">
  (row 8 is the fixed flange, panda_link8); joint limits
      q_min = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
      q_max = [ 2.8973,  1.7628,  2.8973, -0.0698,  2.8973,  3.7525,  2.8973]
      dq_max = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61] rad/s,
      tau_max = [87, 87, 87, 87, 12, 12, 12] Nm.
  Hand: panda_hand = flange rotated -pi/4 about z; panda_hand_tcp 0.1034 m
  along the hand z; fingers prismatic 0 .. 0.04 m at 0.0584 m along the hand z.
  Pinocchio FK of this file equals the DH formula and example-robot-data's
  panda.urdf at panda_link8 / panda_hand / panda_hand_tcp.

  Collision: each arm link is one capsule written as <cylinder> + two
  <sphere>s at the segment ends, sized to enclose the franka_description
  collision mesh of that link (min-volume fit, radius + >= 3 mm margin);
  hand and fingers are boxes around their meshes.
  Inertials: approximate masses, inertia of a uniform solid filling the
  primitive (plausible, not identified; only so that dynamics libraries load).

  Bimanual: root link "torso" (fixed pedestal, box collision, base frame = world,
  z up, x forward toward the table).  Two copies of the arm, names prefixed
  left_ / right_, mounted by fixed joints left_mount / right_mount:
      left_panda_link0 at xyz = (0 0.25 1) rpy = (0 1.5708 0.523599)
      right_panda_link0 at xyz = (0 -0.25 1) rpy = (0 1.5708 -0.523599)
  i.e. each base's z axis (joint 1) points forward and 30 deg outward, horizontal
  (rpy = (0, pi/2, +-pi/6)); base x points down.  Torso box x -0.35..0,
  |y| <= 0.22, z 0..1.1.  For a table top at z = 0.75 in front (x ~ 0.4 .. 0.9),
  the table-middle goal (0.6, 0, 0.8), hand pointing down, is reachable by both
  arms free of collisions, manipulability ~0.07-0.08 (scripts/robot_asset_search.py,
  option middle).  Ready states: bimanual.srdf.
-->
<robot name="bimanual_panda">
  <link name="torso">
    <collision>
      <origin xyz="-0.175 0 0.55" rpy="0 0 0"/>
      <geometry><box size="0.35 0.44 1.1"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.175 0 0.55" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="4.67867" ixy="0" ixz="0" iyy="4.44167" iyz="0" izz="1.05367"/>
    </inertial>
  </link>
  <joint name="left_mount" type="fixed">
    <parent link="torso"/>
    <child link="left_panda_link0"/>
    <origin xyz="0 0.25 1" rpy="0 1.5707963267948966 0.5235987755982988"/>
  </joint>
  <link name="left_panda_link0">
    <collision>
      <origin xyz="-0.0295 0 0.04" rpy="0 1.243969673864956 0"/>
      <geometry><cylinder radius="0.11" length="0.0622977"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.059 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0295 0 0.04" rpy="0 1.243969673864956 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.00346429" ixy="0" ixz="0" iyy="0.00346429" iyz="0" izz="0.0038115"/>
    </inertial>
  </link>
  <joint name="left_panda_joint1" type="revolute">
    <parent link="left_panda_link0"/>
    <child link="left_panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="left_panda_link1">
    <collision>
      <origin xyz="0 -0.027 -0.0695" rpy="-2.7805248970072816 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1528561"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.054 0.002" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.141" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.027 -0.0695" rpy="-2.7805248970072816 0 0"/>
      <mass value="4.97"/>
      <inertia ixx="0.0304089" ixy="0" ixz="0" iyy="0.0304089" iyz="0" izz="0.015904"/>
    </inertial>
  </link>
  <joint name="left_panda_joint2" type="revolute">
    <parent link="left_panda_link1"/>
    <child link="left_panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="left_panda_link2">
    <collision>
      <origin xyz="0 -0.072 0.026" rpy="1.9416876156075589 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1545057"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.054" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.144 -0.002" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.072 0.026" rpy="1.9416876156075589 0 0"/>
      <mass value="0.65"/>
      <inertia ixx="0.00401878" ixy="0" ixz="0" iyy="0.00401878" iyz="0" izz="0.00208"/>
    </inertial>
  </link>
  <joint name="left_panda_joint3" type="revolute">
    <parent link="left_panda_link2"/>
    <child link="left_panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="left_panda_link3">
    <collision>
      <origin xyz="0.036 0.018 -0.045" rpy="-0.48995732625372834 0.7338973524462229 -0.19159025593312215"/>
      <geometry><cylinder radius="0.075" length="0.1373608"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 -0.006 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.082 0.042 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.036 0.018 -0.045" rpy="-0.48995732625372834 0.7338973524462229 -0.19159025593312215"/>
      <mass value="3.23"/>
      <inertia ixx="0.0166808" ixy="0" ixz="0" iyy="0.0166808" iyz="0" izz="0.00908437"/>
    </inertial>
  </link>
  <joint name="left_panda_joint4" type="revolute">
    <parent link="left_panda_link3"/>
    <child link="left_panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="left_panda_link4">
    <collision>
      <origin xyz="-0.0395 0.0435 0.021" rpy="1.1217107951868293 0.7087919485473549 0.45673862702605583"/>
      <geometry><cylinder radius="0.075" length="0.1213672"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.079 0.085 0.001" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.002 0.041" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0395 0.0435 0.021" rpy="1.1217107951868293 0.7087919485473549 0.45673862702605583"/>
      <mass value="3.59"/>
      <inertia ixx="0.0165843" ixy="0" ixz="0" iyy="0.0165843" iyz="0" izz="0.0100969"/>
    </inertial>
  </link>
  <joint name="left_panda_joint5" type="revolute">
    <parent link="left_panda_link4"/>
    <child link="left_panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="left_panda_link5">
    <collision>
      <origin xyz="0 0.037 -0.1185" rpy="2.91756900655187 0 0"/>
      <geometry><cylinder radius="0.075" length="0.2430741"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.064 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.01 -0.237" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.037 -0.1185" rpy="2.91756900655187 0 0"/>
      <mass value="1.23"/>
      <inertia ixx="0.0120997" ixy="0" ixz="0" iyy="0.0120997" iyz="0" izz="0.00345937"/>
    </inertial>
  </link>
  <joint name="left_panda_joint6" type="revolute">
    <parent link="left_panda_link5"/>
    <child link="left_panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="left_panda_link6">
    <collision>
      <origin xyz="0.053 0.007 0.008" rpy="-3.0309354324158977 1.3029827992432765 -2.996586281471832"/>
      <geometry><cylinder radius="0.08" length="0.0684398"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.02 0.006 0.017" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.086 0.008 -0.001" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.053 0.007 0.008" rpy="-3.0309354324158977 1.3029827992432765 -2.996586281471832"/>
      <mass value="1.67"/>
      <inertia ixx="0.00573845" ixy="0" ixz="0" iyy="0.00573845" iyz="0" izz="0.005344"/>
    </inertial>
  </link>
  <joint name="left_panda_joint7" type="revolute">
    <parent link="left_panda_link6"/>
    <child link="left_panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="left_panda_link7">
    <collision>
      <origin xyz="0.012 0.0115 0.0775" rpy="-1.3203532371835442 0.8032678508264599 -0.6370404336840999"/>
      <geometry><cylinder radius="0.055" length="0.0639218"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.011 -0.01 0.072" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.035 0.033 0.083" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.012 0.0115 0.0775" rpy="-1.3203532371835442 0.8032678508264599 -0.6370404336840999"/>
      <mass value="0.74"/>
      <inertia ixx="0.00143174" ixy="0" ixz="0" iyy="0.00143174" iyz="0" izz="0.00111925"/>
    </inertial>
  </link>
  <link name="left_panda_link8">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="left_panda_joint8" type="fixed">
    <parent link="left_panda_link7"/>
    <child link="left_panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="left_panda_hand">
    <collision>
      <origin xyz="0 -0.002 0.02" rpy="0 0 0"/>
      <geometry><box size="0.066 0.21 0.094"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.002 0.02" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.00322027" ixy="0" ixz="0" iyy="0.000802513" iyz="0" izz="0.00294774"/>
    </inertial>
  </link>
  <joint name="left_panda_hand_joint" type="fixed">
    <parent link="left_panda_link8"/>
    <child link="left_panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="left_panda_hand_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="left_panda_hand_tcp_joint" type="fixed">
    <parent link="left_panda_hand"/>
    <child link="left_panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="left_panda_leftfinger">
    <collision>
      <origin xyz="0 0.0134 0.027" rpy="0 0 0"/>
      <geometry><box size="0.022 0.0272 0.054"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.0134 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="4.5698e-06" ixy="0" ixz="0" iyy="4.25e-06" iyz="0" izz="1.5298e-06"/>
    </inertial>
  </link>
  <joint name="left_panda_finger_joint1" type="prismatic">
    <parent link="left_panda_hand"/>
    <child link="left_panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100"/>
  </joint>
  <link name="left_panda_rightfinger">
    <collision>
      <origin xyz="0 -0.0134 0.027" rpy="0 0 0"/>
      <geometry><box size="0.022 0.0272 0.054"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.0134 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="4.5698e-06" ixy="0" ixz="0" iyy="4.25e-06" iyz="0" izz="1.5298e-06"/>
    </inertial>
  </link>
  <joint name="left_panda_finger_joint2" type="prismatic">
    <parent link="left_panda_hand"/>
    <child link="left_panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100"/>
    <mimic joint="left_panda_finger_joint1"/>
  </joint>
  <joint name="right_mount" type="fixed">
    <parent link="torso"/>
    <child link="right_panda_link0"/>
    <origin xyz="0 -0.25 1" rpy="0 1.5707963267948966 -0.5235987755982988"/>
  </joint>
  <link name="right_panda_link0">
    <collision>
      <origin xyz="-0.0295 0 0.04" rpy="0 1.243969673864956 0"/>
      <geometry><cylinder radius="0.11" length="0.0622977"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.059 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.11"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0295 0 0.04" rpy="0 1.243969673864956 0"/>
      <mass value="0.63"/>
      <inertia ixx="0.00346429" ixy="0" ixz="0" iyy="0.00346429" iyz="0" izz="0.0038115"/>
    </inertial>
  </link>
  <joint name="right_panda_joint1" type="revolute">
    <parent link="right_panda_link0"/>
    <child link="right_panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="right_panda_link1">
    <collision>
      <origin xyz="0 -0.027 -0.0695" rpy="-2.7805248970072816 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1528561"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.054 0.002" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.141" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.027 -0.0695" rpy="-2.7805248970072816 0 0"/>
      <mass value="4.97"/>
      <inertia ixx="0.0304089" ixy="0" ixz="0" iyy="0.0304089" iyz="0" izz="0.015904"/>
    </inertial>
  </link>
  <joint name="right_panda_joint2" type="revolute">
    <parent link="right_panda_link1"/>
    <child link="right_panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
  </joint>
  <link name="right_panda_link2">
    <collision>
      <origin xyz="0 -0.072 0.026" rpy="1.9416876156075589 0 0"/>
      <geometry><cylinder radius="0.08" length="0.1545057"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.054" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.144 -0.002" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.072 0.026" rpy="1.9416876156075589 0 0"/>
      <mass value="0.65"/>
      <inertia ixx="0.00401878" ixy="0" ixz="0" iyy="0.00401878" iyz="0" izz="0.00208"/>
    </inertial>
  </link>
  <joint name="right_panda_joint3" type="revolute">
    <parent link="right_panda_link2"/>
    <child link="right_panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
  </joint>
  <link name="right_panda_link3">
    <collision>
      <origin xyz="0.036 0.018 -0.045" rpy="-0.48995732625372834 0.7338973524462229 -0.19159025593312215"/>
      <geometry><cylinder radius="0.075" length="0.1373608"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.01 -0.006 -0.09" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.082 0.042 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.036 0.018 -0.045" rpy="-0.48995732625372834 0.7338973524462229 -0.19159025593312215"/>
      <mass value="3.23"/>
      <inertia ixx="0.0166808" ixy="0" ixz="0" iyy="0.0166808" iyz="0" izz="0.00908437"/>
    </inertial>
  </link>
  <joint name="right_panda_joint4" type="revolute">
    <parent link="right_panda_link3"/>
    <child link="right_panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
  </joint>
  <link name="right_panda_link4">
    <collision>
      <origin xyz="-0.0395 0.0435 0.021" rpy="1.1217107951868293 0.7087919485473549 0.45673862702605583"/>
      <geometry><cylinder radius="0.075" length="0.1213672"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.079 0.085 0.001" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.002 0.041" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="-0.0395 0.0435 0.021" rpy="1.1217107951868293 0.7087919485473549 0.45673862702605583"/>
      <mass value="3.59"/>
      <inertia ixx="0.0165843" ixy="0" ixz="0" iyy="0.0165843" iyz="0" izz="0.0100969"/>
    </inertial>
  </link>
  <joint name="right_panda_joint5" type="revolute">
    <parent link="right_panda_link4"/>
    <child link="right_panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="right_panda_link5">
    <collision>
      <origin xyz="0 0.037 -0.1185" rpy="2.91756900655187 0 0"/>
      <geometry><cylinder radius="0.075" length="0.2430741"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.064 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.01 -0.237" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.037 -0.1185" rpy="2.91756900655187 0 0"/>
      <mass value="1.23"/>
      <inertia ixx="0.0120997" ixy="0" ixz="0" iyy="0.0120997" iyz="0" izz="0.00345937"/>
    </inertial>
  </link>
  <joint name="right_panda_joint6" type="revolute">
    <parent link="right_panda_link5"/>
    <child link="right_panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
  </joint>
  <link name="right_panda_link6">
    <collision>
      <origin xyz="0.053 0.007 0.008" rpy="-3.0309354324158977 1.3029827992432765 -2.996586281471832"/>
      <geometry><cylinder radius="0.08" length="0.0684398"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.02 0.006 0.017" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.086 0.008 -0.001" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.053 0.007 0.008" rpy="-3.0309354324158977 1.3029827992432765 -2.996586281471832"/>
      <mass value="1.67"/>
      <inertia ixx="0.00573845" ixy="0" ixz="0" iyy="0.00573845" iyz="0" izz="0.005344"/>
    </inertial>
  </link>
  <joint name="right_panda_joint7" type="revolute">
    <parent link="right_panda_link6"/>
    <child link="right_panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
  </joint>
  <link name="right_panda_link7">
    <collision>
      <origin xyz="0.012 0.0115 0.0775" rpy="-1.3203532371835442 0.8032678508264599 -0.6370404336840999"/>
      <geometry><cylinder radius="0.055" length="0.0639218"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.011 -0.01 0.072" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.035 0.033 0.083" rpy="0 0 0"/>
      <geometry><sphere radius="0.055"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0.012 0.0115 0.0775" rpy="-1.3203532371835442 0.8032678508264599 -0.6370404336840999"/>
      <mass value="0.74"/>
      <inertia ixx="0.00143174" ixy="0" ixz="0" iyy="0.00143174" iyz="0" izz="0.00111925"/>
    </inertial>
  </link>
  <link name="right_panda_link8">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="right_panda_joint8" type="fixed">
    <parent link="right_panda_link7"/>
    <child link="right_panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="right_panda_hand">
    <collision>
      <origin xyz="0 -0.002 0.02" rpy="0 0 0"/>
      <geometry><box size="0.066 0.21 0.094"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.002 0.02" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.00322027" ixy="0" ixz="0" iyy="0.000802513" iyz="0" izz="0.00294774"/>
    </inertial>
  </link>
  <joint name="right_panda_hand_joint" type="fixed">
    <parent link="right_panda_link8"/>
    <child link="right_panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <link name="right_panda_hand_tcp">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-07" ixy="0" ixz="0" iyy="1e-07" iyz="0" izz="1e-07"/>
    </inertial>
  </link>
  <joint name="right_panda_hand_tcp_joint" type="fixed">
    <parent link="right_panda_hand"/>
    <child link="right_panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <link name="right_panda_leftfinger">
    <collision>
      <origin xyz="0 0.0134 0.027" rpy="0 0 0"/>
      <geometry><box size="0.022 0.0272 0.054"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 0.0134 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="4.5698e-06" ixy="0" ixz="0" iyy="4.25e-06" iyz="0" izz="1.5298e-06"/>
    </inertial>
  </link>
  <joint name="right_panda_finger_joint1" type="prismatic">
    <parent link="right_panda_hand"/>
    <child link="right_panda_leftfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100"/>
  </joint>
  <link name="right_panda_rightfinger">
    <collision>
      <origin xyz="0 -0.0134 0.027" rpy="0 0 0"/>
      <geometry><box size="0.022 0.0272 0.054"/></geometry>
    </collision>
    <inertial>
      <origin xyz="0 -0.0134 0.027" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="4.5698e-06" ixy="0" ixz="0" iyy="4.25e-06" iyz="0" izz="1.5298e-06"/>
    </inertial>
  </link>
  <joint name="right_panda_finger_joint2" type="prismatic">
    <parent link="right_panda_hand"/>
    <child link="right_panda_rightfinger"/>
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="100"/>
    <mimic joint="right_panda_finger_joint1"/>
  </joint>
</robot>
