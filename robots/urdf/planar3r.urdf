<?xml version="1.0"?>
<!-- The paper's planar 3R arm (Yao et al. 2010, §3): l1 = l2 = l3 = 100 mm.
     Angles from the +y axis, positive clockwise about z: every joint axis is -z and each
     link points along +y of its joint frame, so link i points along (sin φi, cos φi),
     φi = θ1 + ... + θi. Angles range within (-π, π]. Inertias are nominal (kinematics only). -->
<robot name="planar3r">
  <link name="base"/>
  <joint name="theta1" type="revolute">
    <parent link="base"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="10"/>
  </joint>
  <link name="link1">
    <inertial><origin xyz="0 0.05 0"/><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
  <joint name="theta2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="10"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="0 0.05 0"/><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
  <joint name="theta3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="10"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0 0.05 0"/><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/><child link="tip"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
