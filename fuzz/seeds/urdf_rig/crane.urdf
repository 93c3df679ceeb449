<?xml version="1.0"?>
<!-- A camera crane on a dolly track: the dolly runs 4 m along the track (+X), the column
     swings and the 2 m boom lifts, and a leveled pan-tilt head at the boom's end carries
     the camera. Written for the GAIT runtime's tests and examples. -->
<robot name="crane">
  <link name="track">
    <collision>
      <origin xyz="2.0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="4.4 0.6 0.06"/></geometry>
    </collision>
  </link>
  <joint name="dolly" type="prismatic">
    <parent link="track"/>
    <child link="dolly_link"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="4.0" velocity="0.8" effort="100"/>
  </joint>
  <link name="dolly_link">
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.5 0.5 0.2"/></geometry>
    </collision>
  </link>
  <joint name="swing" type="revolute">
    <parent link="dolly_link"/>
    <child link="column_link"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" velocity="0.8" effort="100"/>
  </joint>
  <link name="column_link">
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="1.0"/></geometry>
    </collision>
  </link>
  <joint name="boom_lift" type="revolute">
    <parent link="column_link"/>
    <child link="boom_link"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6" upper="1.0" velocity="0.5" effort="100"/>
  </joint>
  <link name="boom_link">
    <collision>
      <origin xyz="1.0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="2.0"/></geometry>
    </collision>
  </link>
  <!-- The remote head's leveling motor: turns the head back against the boom's lift so
       the pan axis can stay vertical. -->
  <joint name="head_level" type="revolute">
    <parent link="boom_link"/>
    <child link="head_level_link"/>
    <origin xyz="2.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.0" upper="1.0" velocity="0.8" effort="50"/>
  </joint>
  <link name="head_level_link"/>
  <joint name="head_pan" type="revolute">
    <parent link="head_level_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" velocity="1.5" effort="10"/>
  </joint>
  <link name="head_pan_link"/>
  <joint name="head_tilt" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.4" upper="1.4" velocity="1.5" effort="10"/>
  </joint>
  <link name="head_tilt_link">
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.09 0.08"/></geometry>
    </collision>
  </link>
  <joint name="camera_mount" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="camera_optical_frame"/>
    <origin xyz="0.12 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="camera_optical_frame"/>
</robot>
