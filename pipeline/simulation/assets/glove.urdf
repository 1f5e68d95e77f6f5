<?xml version="1.0"?>
<!-- A person's gloved hand with a bit of bare wrist, and no arm: the free-motion
demonstration (pipeline/capture/agents/free_motion.py) moves it through the air in front of the
robot. The hand's visuals are human_arm.urdf's (a test checks that they are the same); the
link frame is at the wrist, the fingers point along -z (their tips curled towards +x), the
palm faces +x. No collision. -->
<robot name="glove">
  <material name="skin"><color rgba="0.86 0.64 0.50 1"/></material>
  <material name="glove"><color rgba="0.9 0.9 0.9 1"/></material>
  <link name="hand">
    <inertial><mass value="0.4"/><inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0003"/></inertial>
    <visual name="palm"><origin xyz="0 0 -0.05"/><geometry><box size="0.028 0.085 0.10"/></geometry><material name="glove"/></visual>
    <visual name="fingers"><origin xyz="0 0 -0.1225"/><geometry><box size="0.02 0.078 0.045"/></geometry><material name="glove"/></visual>
    <visual name="fingertips"><origin xyz="0.025 0 -0.135"/><geometry><box size="0.03 0.078 0.02"/></geometry><material name="glove"/></visual>
    <visual name="thumb"><origin xyz="0.012 -0.052 -0.065"/><geometry><box size="0.022 0.024 0.06"/></geometry><material name="glove"/></visual>
  </link>
  <link name="wrist">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.03" length="0.10"/></geometry><material name="skin"/></visual>
  </link>
  <joint name="wrist" type="fixed">
    <parent link="hand"/><child link="wrist"/><origin xyz="0 0 0"/>
  </joint>
</robot>
