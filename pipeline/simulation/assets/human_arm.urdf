<?xml version="1.0"?>
<!-- A seated adult's right arm, for the robot to watch (pipeline/capture/agents/piano_human.py).

Frame of the base (`torso`): x forward (where the person faces), y to the person's left, z up;
its origin is the right shoulder's centre. At zero every joint leaves the arm hanging down
(-z) with the palm facing the body (+y), the thumb forward.

Lengths (an adult's, 50th percentile): upper arm 0.30 m, forearm 0.26 m, hand 0.18 m
(wrist to the middle fingertip along the finger), the fingers curled as a pianist's: their
tips bend 90 deg towards the palm, so that with the palm near horizontal the fingertip is
under the knuckles and the hand centre 3-4 cm above the key it presses. Six joints, none of them the iCub's layout: a 3-joint
shoulder (flexion, abduction, rotation about the upper arm), the elbow, forearm pronation
and wrist flexion.

Colours: a blue shirt (torso, sleeve), skin (forearm, head) and a GREY GLOVE (the hand:
the same colour as the iCub's hand, 0.9 grey, so that the robot's grey-blob tracker sees it
as it sees its own hand). Only the hand collides (a 7 mm fingertip sphere at the curled middle finger):
the rest of the arm is visual, so it cannot knock the keyboard.
-->
<robot name="human_arm">
  <material name="shirt"><color rgba="0.16 0.28 0.62 1"/></material>
  <material name="skin"><color rgba="0.86 0.64 0.50 1"/></material>
  <material name="hair"><color rgba="0.30 0.18 0.10 1"/></material>
  <material name="glove"><color rgba="0.9 0.9 0.9 1"/></material>

  <link name="torso">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><origin xyz="-0.03 0.18 -0.24"/><geometry><box size="0.22 0.40 0.52"/></geometry><material name="shirt"/></visual>
    <visual><origin xyz="-0.03 0.18 0.10"/><geometry><cylinder radius="0.05" length="0.10"/></geometry><material name="skin"/></visual>
    <visual><origin xyz="-0.02 0.18 0.24"/><geometry><sphere radius="0.10"/></geometry><material name="skin"/></visual>
    <visual><origin xyz="-0.05 0.18 0.28"/><geometry><sphere radius="0.095"/></geometry><material name="hair"/></visual>
  </link>

  <link name="shoulder_1">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="shoulder_2">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
  </link>
  <link name="upper_arm">
    <inertial><origin xyz="0 0 -0.14"/><mass value="2.0"/><inertia ixx="0.016" ixy="0" ixz="0" iyy="0.016" iyz="0" izz="0.002"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><sphere radius="0.055"/></geometry><material name="shirt"/></visual>
    <visual><origin xyz="0 0 -0.15"/><geometry><cylinder radius="0.048" length="0.30"/></geometry><material name="shirt"/></visual>
  </link>
  <link name="forearm_1">
    <inertial><mass value="0.05"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><sphere radius="0.045"/></geometry><material name="shirt"/></visual>
  </link>
  <link name="forearm">
    <inertial><origin xyz="0 0 -0.11"/><mass value="1.2"/><inertia ixx="0.007" ixy="0" ixz="0" iyy="0.007" iyz="0" izz="0.001"/></inertial>
    <visual><origin xyz="0 0 -0.045"/><geometry><cylinder radius="0.045" length="0.09"/></geometry><material name="shirt"/></visual>
    <visual><origin xyz="0 0 -0.165"/><geometry><cylinder radius="0.033" length="0.19"/></geometry><material name="skin"/></visual>
  </link>
  <!-- The hand: its link frame is at the wrist, the fingers point along -z, the palm faces +x,
       the thumb is on the -y side (the forearm's frame is turned 90 deg about its axis, so
       that at zero the palm faces the body). Inertia at the link frame (PyBullet's IK
       targets it). -->
  <link name="hand">
    <inertial><mass value="0.4"/><inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0003"/></inertial>
    <visual name="palm"><origin xyz="0 0 -0.05"/><geometry><box size="0.028 0.085 0.10"/></geometry><material name="glove"/></visual>
    <visual name="fingers"><origin xyz="0 0 -0.1225"/><geometry><box size="0.02 0.078 0.045"/></geometry><material name="glove"/></visual>
    <visual name="fingertips"><origin xyz="0.025 0 -0.135"/><geometry><box size="0.03 0.078 0.02"/></geometry><material name="glove"/></visual>
    <visual name="thumb"><origin xyz="0.012 -0.052 -0.065"/><geometry><box size="0.022 0.024 0.06"/></geometry><material name="glove"/></visual>
    <collision name="fingertip"><origin xyz="0.035 0 -0.137"/><geometry><sphere radius="0.007"/></geometry></collision>
  </link>

  <joint name="shoulder_flexion" type="revolute">
    <parent link="torso"/><child link="shoulder_1"/><origin xyz="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-0.87" upper="3.1" effort="80" velocity="3"/>
  </joint>
  <joint name="shoulder_abduction" type="revolute">
    <parent link="shoulder_1"/><child link="shoulder_2"/><origin xyz="0 0 0"/><axis xyz="-1 0 0"/>
    <limit lower="-0.5" upper="2.6" effort="80" velocity="3"/>
  </joint>
  <joint name="shoulder_rotation" type="revolute">
    <parent link="shoulder_2"/><child link="upper_arm"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.5" upper="1.5" effort="60" velocity="3"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm_1"/><origin xyz="0 0 -0.30"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="2.5" effort="60" velocity="3"/>
  </joint>
  <joint name="forearm_pronation" type="revolute">
    <parent link="forearm_1"/><child link="forearm"/><origin xyz="0 0 0" rpy="0 0 1.5707963267948966"/><axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.9" effort="20" velocity="3"/>
  </joint>
  <joint name="wrist_flexion" type="revolute">
    <parent link="forearm"/><child link="hand"/><origin xyz="0 0 -0.26"/><axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.2" effort="15" velocity="3"/>
  </joint>
</robot>
