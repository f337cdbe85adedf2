<!--
  TEO-like humanoid upper body (after the TEO humanoid of Universidad Carlos III de Madrid),
  built from primitives for the cgda-gym tasks.

  The trunk and head stand on a fixed pedestal; only the RIGHT arm moves. It has six hinge joints,
  in the order of TEO's arm chain:

    shoulder_pitch  + raises the arm forward          (axis -y of the shoulder)
    shoulder_roll   + abducts the arm (away from body) (axis -x)
    shoulder_yaw    + rotates the upper arm about its long axis (axis +z of the upper arm)
    elbow_pitch     + flexes the elbow (0 = straight arm)
    wrist_yaw       + rotates the hand about the forearm's long axis
    wrist_pitch     + flexes the hand towards the palm

  Frames: world x points forward (towards the table), y to the robot's left, z up. With all joints
  at zero the arm hangs straight down at the robot's side with the palm facing forward (+x) and
  the thumb away from the body (the anatomical reference pose).

  Sizes: shoulder 1.25 m above the floor, upper arm 0.30 m (shoulder to elbow), forearm 0.30 m
  (elbow to wrist), hand 0.17 m (wrist to finger tips). The `grip` site is the centre of the palm
  surface: a grasped object rests against the palm there. The `nozzle` geom is a spray nozzle on
  the back of the hand for painting; the `nozzle` site is its opening, its z axis the spray
  direction (out of the back of the hand, opposite the palm normal). The sites `shoulder_point`,
  `elbow_point`, `wrist_point` and `hand_point` (the finger tips' line, on the hand's centre line)
  are the points a skeleton tracker follows: `cgda demos --arm` records them.

  Control: one position actuator per joint, named like its joint, with ctrlrange equal to the
  joint range (inheritrange="1"). The arm links carry gravcomp="1", which stands for the gravity
  compensation of the real robot's joint controllers, so the gains only have to move the arm and
  a held object, not to hold its weight. Gains (per class below) give critically damped responses
  that settle on a new target in about 0.3 s.

  This file compiles on its own (for inspection); scene.xml includes it and adds the table, the
  object, the cameras and the `home` keyframe.
-->
<mujoco model="teo_arm">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="teo">
      <joint type="hinge" limited="true"/>
      <geom group="1" material="teo_white" density="1000" condim="3" friction="1 0.005 0.0001"/>
      <site group="5" rgba="1 0.3 0.3 1"/>
      <position inheritrange="1"/>
      <default class="shoulder">
        <joint armature="0.1" damping="2"/>
        <position kp="300" kv="26" forcerange="-150 150"/>
      </default>
      <default class="elbow">
        <joint armature="0.05" damping="1"/>
        <position kp="100" kv="8" forcerange="-80 80"/>
      </default>
      <default class="wrist">
        <joint armature="0.01" damping="0.2"/>
        <position kp="15" kv="0.8" forcerange="-20 20"/>
      </default>
      <default class="motor_housing">
        <geom type="cylinder" material="teo_dark"/>
      </default>
      <default class="finger">
        <geom type="capsule" size="0.009" material="teo_dark"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="teo_white" rgba="0.88 0.88 0.9 1" specular="0.3" shininess="0.4"/>
    <material name="teo_dark" rgba="0.22 0.24 0.28 1" specular="0.2" shininess="0.3"/>
    <material name="teo_blue" rgba="0.1 0.3 0.75 1" specular="0.3" shininess="0.4"/>
    <material name="teo_lens" rgba="0.02 0.02 0.02 1" specular="0.8" shininess="0.9"/>
    <material name="marker_red" rgba="0.85 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <!-- Fixed upper body: pedestal, waist, trunk, neck and head. No joint: welded to the world. -->
    <body name="torso" childclass="teo">
      <geom name="base_plate" type="cylinder" size="0.25 0.02" pos="0 0 0.02" material="teo_dark"/>
      <geom name="pedestal" type="cylinder" size="0.07 0.4" pos="0 0 0.42" material="teo_dark"/>
      <geom name="waist" type="box" size="0.1 0.14 0.07" pos="0 0 0.86" material="teo_blue"/>
      <geom name="trunk" type="box" size="0.1 0.15 0.19" pos="0 0 1.12"/>
      <geom name="chest_plate" type="box" size="0.01 0.1 0.08" pos="0.1 0 1.17" material="teo_blue"/>
      <geom name="shoulder_bar" type="capsule" fromto="0 -0.14 1.25 0 0.14 1.25" size="0.05"/>
      <geom name="neck" type="cylinder" size="0.035 0.05" pos="0 0 1.34" material="teo_dark"/>
      <geom name="head" type="box" size="0.09 0.08 0.1" pos="0.01 0 1.48"/>
      <geom name="left_eye" type="cylinder" size="0.018 0.01" pos="0.1 0.04 1.5" zaxis="1 0 0" material="teo_lens"/>
      <geom name="right_eye" type="cylinder" size="0.018 0.01" pos="0.1 -0.04 1.5" zaxis="1 0 0" material="teo_lens"/>
      <!-- Left arm: not actuated in these tasks, hanging at the side as part of the fixed body. -->
      <geom name="left_shoulder" class="motor_housing" fromto="0 0.2 1.25 0 0.28 1.25" size="0.055"/>
      <geom name="left_upper_arm" type="capsule" fromto="0 0.24 1.2 0 0.24 0.98" size="0.045"/>
      <geom name="left_elbow" class="motor_housing" fromto="0 0.2 0.95 0 0.28 0.95" size="0.045"/>
      <geom name="left_forearm" type="capsule" fromto="0 0.24 0.91 0 0.24 0.7" size="0.04"/>
      <geom name="left_hand" type="box" size="0.04 0.015 0.07" pos="0 0.24 0.59" material="teo_dark"/>

      <!-- Right arm. -->
      <body name="shoulder_pitch_link" pos="0 -0.24 1.25" gravcomp="1">
        <joint name="shoulder_pitch" class="shoulder" axis="0 -1 0" range="-0.8 2.6"/>
        <site name="shoulder_point" size="0.01"/>
        <geom name="shoulder_housing" class="motor_housing" fromto="0 0.04 0 0 -0.04 0" size="0.055"/>
        <body name="shoulder_roll_link" gravcomp="1">
          <joint name="shoulder_roll" class="shoulder" axis="-1 0 0" range="-0.35 1.6"/>
          <geom name="shoulder_ball" type="sphere" size="0.05" pos="0 -0.01 -0.03"/>
          <body name="upper_arm" gravcomp="1">
            <joint name="shoulder_yaw" class="shoulder" axis="0 0 1" range="-1.6 1.6"/>
            <geom name="upper_arm" type="capsule" fromto="0 0 -0.06 0 0 -0.25" size="0.045"/>
            <geom name="upper_arm_band" class="motor_housing" size="0.048 0.02" pos="0 0 -0.08"/>
            <body name="forearm" pos="0 0 -0.3" gravcomp="1">
              <joint name="elbow_pitch" class="elbow" axis="0 -1 0" range="0 2.4"/>
              <site name="elbow_point" size="0.01"/>
              <geom name="elbow_housing" class="motor_housing" fromto="0 0.045 0 0 -0.045 0" size="0.045"/>
              <geom name="forearm" type="capsule" fromto="0 0 -0.05 0 0 -0.24" size="0.038"/>
              <body name="wrist" pos="0 0 -0.28" gravcomp="1">
                <joint name="wrist_yaw" class="wrist" axis="0 0 1" range="-1.8 1.8"/>
                <site name="wrist_point" size="0.01"/>
                <geom name="wrist_housing" class="motor_housing" size="0.033 0.012"/>
                <body name="hand" pos="0 0 -0.025" gravcomp="1">
                  <joint name="wrist_pitch" class="wrist" axis="0 -1 0" range="-1.4 1.4"/>
                  <include file="hand.xml"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The shoulder ball sits against the shoulder bar of the trunk by design. The upper arm and
         the rest of the arm do collide with the trunk. -->
    <exclude body1="torso" body2="shoulder_roll_link"/>
    <!-- Links two apart in the chain that overlap at their shared joint. -->
    <exclude body1="shoulder_pitch_link" body2="upper_arm"/>
    <exclude body1="forearm" body2="hand"/>
  </contact>

  <actuator>
    <position name="shoulder_pitch" joint="shoulder_pitch" class="shoulder"/>
    <position name="shoulder_roll" joint="shoulder_roll" class="shoulder"/>
    <position name="shoulder_yaw" joint="shoulder_yaw" class="shoulder"/>
    <position name="elbow_pitch" joint="elbow_pitch" class="elbow"/>
    <position name="wrist_yaw" joint="wrist_yaw" class="wrist"/>
    <position name="wrist_pitch" joint="wrist_pitch" class="wrist"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder_pitch_pos" joint="shoulder_pitch"/>
    <jointpos name="shoulder_roll_pos" joint="shoulder_roll"/>
    <jointpos name="shoulder_yaw_pos" joint="shoulder_yaw"/>
    <jointpos name="elbow_pitch_pos" joint="elbow_pitch"/>
    <jointpos name="wrist_yaw_pos" joint="wrist_yaw"/>
    <jointpos name="wrist_pitch_pos" joint="wrist_pitch"/>
  </sensor>
</mujoco>
