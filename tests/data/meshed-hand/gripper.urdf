<?xml version="1.0"?>
<!-- The meshed generic hand (make.py): a generic two-digit hand for glovemap's tests, written for them: a five-joint
     thumb and a four-joint finger on a palm, nothing named or sized like the
     Shadow Hand (links 5-20 % longer, its own names, a base link above the palm). -->
<robot name="generic_gripper">
  <link name="base"><visual><origin xyz="0 0 0.01"/><geometry><mesh filename="package://gripper_description/meshes/palm.dae"/></geometry></visual></link>
  <link name="palm_link"/>
  <link name="t1"/> <link name="t2"><visual><origin xyz="0 0 0.0" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/t2.stl" scale="1 1 1"/></geometry></visual></link> <link name="t3"/> <link name="t4"><visual><origin xyz="0 0 0.0" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/t4.obj" scale="0.001 0.001 0.001"/></geometry></visual></link> <link name="t5"><visual><origin xyz="0 0 0.015" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/t5.dae" scale="1 1 1"/></geometry></visual><collision><origin xyz="0 0 0.015" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/t5.dae" scale="1 1 1"/></geometry></collision></link>
  <link name="thumb_pad"/>
  <link name="f1"/> <link name="f2"><visual><origin xyz="0 0 0.0" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/f2.stl" scale="1 1 1"/></geometry></visual></link> <link name="f3"><visual><origin xyz="0 0 0.0" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/f3.stl" scale="1 1 1"/></geometry></visual></link> <link name="f4"><visual><origin xyz="0 0 0.0" rpy="0 0 0.4"/><geometry><mesh filename="package://gripper_description/meshes/f4.obj" scale="0.001 0.001 0.001"/></geometry></visual></link>
  <link name="finger_pad"/>
  <joint name="mount" type="fixed">
    <parent link="base"/> <child link="palm_link"/>
    <origin xyz="0 0 0.01" rpy="0 0 0"/>
  </joint>
  <joint name="thumb_yaw" type="revolute">
    <parent link="palm_link"/> <child link="t1"/>
    <origin xyz="0.036 -0.009 0.020" rpy="0 0.7853981633974483 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.0" upper="1.0" effort="1" velocity="1.5"/>
  </joint>
  <joint name="thumb_roll" type="revolute">
    <parent link="t1"/> <child link="t2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.3" effort="1" velocity="1.5"/>
  </joint>
  <joint name="thumb_base" type="revolute">
    <parent link="t2"/> <child link="t3"/>
    <origin xyz="0 0 0.042" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.25" upper="0.25" effort="1" velocity="1.5"/>
  </joint>
  <joint name="thumb_mid" type="revolute">
    <parent link="t3"/> <child link="t4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.7" upper="0.7" effort="1" velocity="1.5"/>
  </joint>
  <joint name="thumb_tip" type="revolute">
    <parent link="t4"/> <child link="t5"/>
    <origin xyz="0 0 0.035" rpy="0 0 -1.5707963267948966"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1.5"/>
  </joint>
  <joint name="thumb_pad_joint" type="fixed">
    <parent link="t5"/> <child link="thumb_pad"/>
    <origin xyz="0 0 0.030" rpy="0 0 0"/>
  </joint>
  <joint name="finger_spread" type="revolute">
    <parent link="palm_link"/> <child link="f1"/>
    <origin xyz="0.033 0 0.090" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3" upper="0.3" effort="1" velocity="1.5"/>
  </joint>
  <joint name="finger_base" type="revolute">
    <parent link="f1"/> <child link="f2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1.5"/>
  </joint>
  <joint name="finger_mid" type="revolute">
    <parent link="f2"/> <child link="f3"/>
    <origin xyz="0 0 0.050" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1.5"/>
  </joint>
  <joint name="finger_end" type="revolute">
    <parent link="f3"/> <child link="f4"/>
    <origin xyz="0 0 0.028" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="1.5" effort="1" velocity="1.5"/>
  </joint>
  <joint name="finger_pad_joint" type="fixed">
    <parent link="f4"/> <child link="finger_pad"/>
    <origin xyz="0 0 0.028" rpy="0 0 0"/>
  </joint>
</robot>
