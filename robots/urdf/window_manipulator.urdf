<?xml version="1.0"?>
<!-- Planar section of the paper's 8-DOF mobile manipulator for window operation
     (Yao et al. 2010, §4, Figs 12-13). Frame: O on the wall's outer face at floor level,
     x into the wall, y up. RECONSTRUCTED (Fig. 13 is not in the text): the platform front HP
     is at x = -848.5 mm + d2, the shoulder P is at height 1200 mm on top of the mounting post
     K-P. theta3: shoulder pitch, angle of PE above the horizontal (counter-clockwise about +z).
     theta4: elbow pitch, clockwise about z, zero where EW is PE turned 45 deg clockwise, so that
     the paper's q0 (d2 = 0, theta3 = theta4 = pi/4) is the "Lambda": PE rising 45 deg,
     EW falling 45 deg, W at (0, 1200) on the wall face. |PE| = |EW| = 600 mm. -->
<robot name="window_manipulator">
  <link name="world_base"/>
  <joint name="d2" type="prismatic">
    <parent link="world_base"/><child link="platform"/>
    <origin xyz="-0.8485 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.0" upper="0.6" effort="100" velocity="0.5"/>
  </joint>
  <link name="platform">
    <inertial><origin xyz="-0.3 0.2 0"/><mass value="50"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="platform"/><child link="upper_arm"/>
    <origin xyz="0 1.2 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="2"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.3 0 0"/><mass value="5"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="theta4" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.6 0 0" rpy="0 0 -0.7853981633974483"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100" velocity="2"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.3 0 0"/><mass value="3"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
  </link>
  <joint name="wrist_joint" type="fixed">
    <parent link="forearm"/><child link="wrist"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="wrist"/>
  <joint name="post_top_joint" type="fixed">
    <parent link="platform"/><child link="post_base"/>
    <origin xyz="0 0.4 0" rpy="0 0 0"/>
  </joint>
  <link name="post_base"/>
</robot>
