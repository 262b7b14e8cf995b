<?xml version="1.0"?>
<!-- tri_hand: a test hand of a different design from pvhand, written to exercise the URDF
     loader: three fingers, the thumb opposing the other two; the palm is not the root link;
     fixed mounting joints with rpy rotations; flexion axes along x; a continuous spread joint;
     a distal joint that mimics the proximal one (coupled, as on many industrial hands); a
     thumb that slides along the palm (prismatic) before it bends. Lengths in m, angles in rad. -->
<robot name="tri_hand">
  <link name="base_link"/>
  <link name="palm"/>
  <joint name="wrist_mount" type="fixed">
    <parent link="base_link"/><child link="palm"/>
    <origin xyz="0 0 0.08" rpy="0 0 0.3"/>
  </joint>

  <!-- finger A: a fixed mount, then knuckle, proximal and a coupled distal joint -->
  <link name="a_mount"/>
  <joint name="a_mount_joint" type="fixed">
    <parent link="palm"/><child link="a_mount"/>
    <origin xyz="-0.03 0.03 0.01" rpy="0 0 1.5707963"/>
  </joint>
  <link name="a_knuckle"/>
  <joint name="a_spread" type="revolute">
    <parent link="a_mount"/><child link="a_knuckle"/>
    <axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="2" velocity="2"/>
  </joint>
  <link name="a_proximal"/>
  <joint name="a_flex" type="revolute">
    <parent link="a_knuckle"/><child link="a_proximal"/>
    <origin xyz="0 0 0.01"/>
    <axis xyz="1 0 0"/><limit lower="-0.3" upper="1.5" effort="2" velocity="2"/>
  </joint>
  <link name="a_distal"/>
  <joint name="a_curl" type="revolute">
    <parent link="a_proximal"/><child link="a_distal"/>
    <origin xyz="0 0 0.045"/>
    <axis xyz="1 0 0"/><limit lower="-0.3" upper="1.5" effort="2" velocity="2"/>
    <mimic joint="a_flex" multiplier="0.8" offset="0.1"/>
  </joint>
  <link name="a_tip"/>
  <joint name="a_tip_joint" type="fixed">
    <parent link="a_distal"/><child link="a_tip"/>
    <origin xyz="0 0.004 0.032"/>
  </joint>

  <!-- finger B: like A but its spread joint is continuous -->
  <link name="b_mount"/>
  <joint name="b_mount_joint" type="fixed">
    <parent link="palm"/><child link="b_mount"/>
    <origin xyz="-0.03 -0.03 0.01" rpy="0 0 1.5707963"/>
  </joint>
  <link name="b_knuckle"/>
  <joint name="b_spread" type="continuous">
    <parent link="b_mount"/><child link="b_knuckle"/>
    <axis xyz="0 0 1"/><limit effort="2" velocity="2"/>
  </joint>
  <link name="b_proximal"/>
  <joint name="b_flex" type="revolute">
    <parent link="b_knuckle"/><child link="b_proximal"/>
    <origin xyz="0 0 0.01"/>
    <axis xyz="1 0 0"/><limit lower="-0.3" upper="1.5" effort="2" velocity="2"/>
  </joint>
  <link name="b_distal"/>
  <joint name="b_curl" type="revolute">
    <parent link="b_proximal"/><child link="b_distal"/>
    <origin xyz="0 0 0.045"/>
    <axis xyz="1 0 0"/><limit lower="-0.3" upper="1.5" effort="2" velocity="2"/>
  </joint>
  <link name="b_tip"/>
  <joint name="b_tip_joint" type="fixed">
    <parent link="b_distal"/><child link="b_tip"/>
    <origin xyz="0 0 0.032"/>
  </joint>

  <!-- the thumb, opposing A and B: it slides along the palm, then bends twice -->
  <link name="t_slider"/>
  <joint name="t_slide" type="prismatic">
    <parent link="palm"/><child link="t_slider"/>
    <origin xyz="0.035 0 0.01" rpy="0 0 -1.5707963"/>
    <axis xyz="0 1 0"/><limit lower="-0.01" upper="0.02" effort="10" velocity="0.05"/>
  </joint>
  <link name="t_proximal"/>
  <joint name="t_flex" type="revolute">
    <parent link="t_slider"/><child link="t_proximal"/>
    <axis xyz="-1 0 0"/><limit lower="-0.4" upper="1.4" effort="2" velocity="2"/>
  </joint>
  <link name="t_distal"/>
  <joint name="t_curl" type="revolute">
    <parent link="t_proximal"/><child link="t_distal"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="-1 0 0"/><limit lower="0" upper="1.6" effort="2" velocity="2"/>
  </joint>
  <link name="t_tip"/>
  <joint name="t_tip_joint" type="fixed">
    <parent link="t_distal"/><child link="t_tip"/>
    <origin xyz="0 0 0.035"/>
  </joint>
</robot>
