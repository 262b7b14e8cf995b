<?xml version="1.0"?>
<!-- pvhand: the built-in hand of pvgrasp, after the paper's 16-servo four-finger hand
     (Lippiello et al., Fig. 9) at human scale. Palm frame: origin at the centre of the palm
     surface (where the camera sits), +z the palm normal (the approach axis, toward the
     object), +x toward finger f0. Four identical fingers stand on a circle of radius 2.5 cm at
     0, 90, 180 and 270 degrees; each has a base joint about the palm normal (spread) and three
     flexion joints (mcp, pip, dip) whose positive angles curl the finger toward the palm axis.
     Links 5.0, 3.5 and 2.5 cm to the fingertip centre; fingertip radius 1 cm; link capsules
     0.9 cm. Limits in rad, speeds in rad/s (AX-12-like), efforts in N m. -->
<robot name="pvhand">
  <link name="palm">
    <visual><origin xyz="0 0 -0.005"/><geometry><cylinder radius="0.05" length="0.01"/></geometry></visual>
    <collision><origin xyz="0 0 -0.005"/><geometry><cylinder radius="0.05" length="0.01"/></geometry></collision>
  </link>
  <link name="f0_root"/>
  <joint name="f0_base" type="revolute">
    <parent link="palm"/><child link="f0_root"/>
    <origin xyz="0.025 0 0" rpy="0 0 0.000000000"/>
    <axis xyz="0 0 1"/><limit lower="-1.2" upper="1.2" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f0_proximal">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></collision>
  </link>
  <joint name="f0_mcp" type="revolute">
    <parent link="f0_root"/><child link="f0_proximal"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-1.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f0_middle">
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></collision>
  </link>
  <joint name="f0_pip" type="revolute">
    <parent link="f0_proximal"/><child link="f0_middle"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.9" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f0_distal">
    <visual><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></visual>
    <collision><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></collision>
  </link>
  <joint name="f0_dip" type="revolute">
    <parent link="f0_middle"/><child link="f0_distal"/>
    <origin xyz="0 0 0.035"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f0_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f0_tip_joint" type="fixed">
    <parent link="f0_distal"/><child link="f0_tip"/><origin xyz="0 0 0.025"/>
  </joint>
  <link name="f1_root"/>
  <joint name="f1_base" type="revolute">
    <parent link="palm"/><child link="f1_root"/>
    <origin xyz="0 0.025 0" rpy="0 0 1.570796327"/>
    <axis xyz="0 0 1"/><limit lower="-1.2" upper="1.2" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f1_proximal">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></collision>
  </link>
  <joint name="f1_mcp" type="revolute">
    <parent link="f1_root"/><child link="f1_proximal"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-1.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f1_middle">
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></collision>
  </link>
  <joint name="f1_pip" type="revolute">
    <parent link="f1_proximal"/><child link="f1_middle"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.9" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f1_distal">
    <visual><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></visual>
    <collision><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></collision>
  </link>
  <joint name="f1_dip" type="revolute">
    <parent link="f1_middle"/><child link="f1_distal"/>
    <origin xyz="0 0 0.035"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f1_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f1_tip_joint" type="fixed">
    <parent link="f1_distal"/><child link="f1_tip"/><origin xyz="0 0 0.025"/>
  </joint>
  <link name="f2_root"/>
  <joint name="f2_base" type="revolute">
    <parent link="palm"/><child link="f2_root"/>
    <origin xyz="-0.025 0 0" rpy="0 0 3.141592654"/>
    <axis xyz="0 0 1"/><limit lower="-1.2" upper="1.2" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f2_proximal">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></collision>
  </link>
  <joint name="f2_mcp" type="revolute">
    <parent link="f2_root"/><child link="f2_proximal"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-1.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f2_middle">
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></collision>
  </link>
  <joint name="f2_pip" type="revolute">
    <parent link="f2_proximal"/><child link="f2_middle"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.9" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f2_distal">
    <visual><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></visual>
    <collision><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></collision>
  </link>
  <joint name="f2_dip" type="revolute">
    <parent link="f2_middle"/><child link="f2_distal"/>
    <origin xyz="0 0 0.035"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f2_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f2_tip_joint" type="fixed">
    <parent link="f2_distal"/><child link="f2_tip"/><origin xyz="0 0 0.025"/>
  </joint>
  <link name="f3_root"/>
  <joint name="f3_base" type="revolute">
    <parent link="palm"/><child link="f3_root"/>
    <origin xyz="0 -0.025 0" rpy="0 0 4.712388980"/>
    <axis xyz="0 0 1"/><limit lower="-1.2" upper="1.2" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f3_proximal">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.009" length="0.05"/></geometry></collision>
  </link>
  <joint name="f3_mcp" type="revolute">
    <parent link="f3_root"/><child link="f3_proximal"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 -1 0"/><limit lower="-1.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f3_middle">
    <visual><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></visual>
    <collision><origin xyz="0 0 0.0175"/><geometry><cylinder radius="0.009" length="0.035"/></geometry></collision>
  </link>
  <joint name="f3_pip" type="revolute">
    <parent link="f3_proximal"/><child link="f3_middle"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.9" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f3_distal">
    <visual><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></visual>
    <collision><origin xyz="0 0 0.0125"/><geometry><cylinder radius="0.009" length="0.025"/></geometry></collision>
  </link>
  <joint name="f3_dip" type="revolute">
    <parent link="f3_middle"/><child link="f3_distal"/>
    <origin xyz="0 0 0.035"/>
    <axis xyz="0 -1 0"/><limit lower="0.0" upper="1.6" effort="1.5" velocity="3.0"/>
  </joint>
  <link name="f3_tip">
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="f3_tip_joint" type="fixed">
    <parent link="f3_distal"/><child link="f3_tip"/><origin xyz="0 0 0.025"/>
  </joint>
</robot>
