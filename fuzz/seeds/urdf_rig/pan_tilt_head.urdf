<?xml version="1.0"?>
<!-- A tripod with a pan-tilt head: the head's pan axis 1.4 m above the floor, the camera
     0.12 m ahead of the tilt axis. Written for the GAIT runtime's tests and examples. -->
<robot name="pan_tilt_head">
  <link name="tripod">
    <collision>
      <origin xyz="0 0 0.65" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="1.3"/></geometry>
    </collision>
  </link>
  <joint name="pan" type="revolute">
    <parent link="tripod"/>
    <child link="pan_link"/>
    <origin xyz="0 0 1.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="2.967" velocity="1.5" effort="10"/>
  </joint>
  <link name="pan_link">
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="tilt" type="revolute">
    <parent link="pan_link"/>
    <child link="tilt_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.396" upper="1.396" velocity="1.5" effort="10"/>
  </joint>
  <link name="tilt_link">
    <collision>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.09 0.08"/></geometry>
    </collision>
  </link>
  <!-- Optical frame: +Z along the head's +X, +X to its right (-Y), +Y down. -->
  <joint name="camera_mount" type="fixed">
    <parent link="tilt_link"/>
    <child link="camera_optical_frame"/>
    <origin xyz="0.12 0 0" rpy="-1.5707963267948966 0 -1.5707963267948966"/>
  </joint>
  <link name="camera_optical_frame"/>
</robot>
