<?xml version="1.0"?>
<!--
  Franka Emika Panda on a mobile base, for pto's articulated robot model (core/kinematic_chain.h).

  Kinematics: the joint origins follow Franka's published (modified/Craig) DH parameters,
    d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = -0.0825, d5 = 0.384, a7 = 0.088, flange d = 0.107,
  each joint origin being Rx(alpha) Tx(a) Tz(d), i.e. xyz = (a, -d sin(alpha), d cos(alpha)),
  rpy = (alpha, 0, 0). Joint limits are Franka's. At zero joints the flange (panda_link8) is at
  (0.088, 0, 0.926) in panda_link0, pointing down.

  Base: base_link's origin is on the floor, centred under a 0.6 x 0.5 x 0.35 m box; panda_link0
  sits on its top surface, 0.1 m forward of the centre. The planar base motion (x, y, yaw) is not
  in this file: it is applied below the root link by the planner.

  Camera: camera_link is fixed on the hand, looking along the hand's approach axis. Its +x axis is
  the optical axis, image right is -y and image up is +z (pto's Camera convention).

  Collision geometry: primitives only, written from the published dimensions and chosen to cover
  each link generously. A "capsule" is one cylinder plus two end spheres (three <collision>
  elements of the same link). Visual geometry is omitted.
-->
<robot name="panda_mobile">
  <!-- Mobile base: box on the floor. -->
  <link name="base_link">
    <collision>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry><box size="0.6 0.5 0.35"/></geometry>
    </collision>
  </link>
  <joint name="base_to_arm" type="fixed">
    <parent link="base_link"/>
    <child link="panda_link0"/>
    <origin xyz="0.1 0 0.35" rpy="0 0 0"/>
  </joint>
  <!-- Arm base: housing of joint 1 and the rear connector. -->
  <link name="panda_link0">
    <collision>
      <origin xyz="0 0 0.075" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.15"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.1 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.12 0.14 0.12"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link1">
    <collision>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.085" length="0.16"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.085"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.570796327 1.570796327"/>
      <geometry><cylinder radius="0.075" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.07 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.07 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link2">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.1 0" rpy="0 1.570796327 -1.570796327"/>
      <geometry><cylinder radius="0.08" length="0.2"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.2 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link3">
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.12"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.12" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.08" length="0.0825"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.0825 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.175"/>
  </joint>
  <link name="panda_link4">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.04125 0.06 0" rpy="0 1.570796327 2.173083673"/>
      <geometry><cylinder radius="0.08" length="0.145624"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="-0.0825 0.12 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link5">
    <collision>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.22"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.27" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.075 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.14"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.075 -0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0.075 -0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link6">
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.09"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.570796327 0"/>
      <geometry><cylinder radius="0.075" length="0.088"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.088 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.570796327 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.61"/>
  </joint>
  <link name="panda_link7">
    <collision>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <geometry><cylinder radius="0.07" length="0.11"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <!-- Flange frame (no geometry of its own). -->
  <link name="panda_link8"/>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981634"/>
  </joint>
  <!-- Gripper: body and the region the (fixed, open) fingers can occupy; z is the approach axis. -->
  <link name="panda_hand">
    <collision>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.075 0.22 0.07"/></geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0.09" rpy="0 0 0"/>
      <geometry><box size="0.04 0.12 0.06"/></geometry>
    </collision>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="camera_link"/>
    <origin xyz="0.06 0 0.045" rpy="0 -1.570796327 0"/>
  </joint>
  <!-- Wrist camera: +x optical axis (the hand's approach axis), -y image right, +z image up. -->
  <link name="camera_link">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.03 0.1 0.025"/></geometry>
    </collision>
  </link>
</robot>
