<!--
  A second robot for the `other-arm` scene variant: a seven-joint arm on a column, of other link
  lengths and joint layout than the TEO-like arm (teo_arm.xml), carrying the same hand (hand.xml).
  The actions' references stay the demonstrations': this arm has to find its own motions for them.

  Joints, shoulder to hand (the first six named as TEO's joints of the same role, so that an
  action's joint list means the same here; the seventh is new):

    shoulder_pitch  + raises the arm forward            (axis -y)
    shoulder_roll   + abducts the arm                   (axis -x)
    shoulder_yaw    + turns the upper arm about its long axis (+z of the upper arm)
    elbow_pitch     + flexes the elbow (0 = straight arm)
    wrist_yaw       + turns the forearm's end about the forearm's long axis
    wrist_pitch     + flexes the hand towards the palm
    wrist_roll      + turns the hand about its own long axis (a spherical wrist with the two above)

  Sizes: shoulder 1.28 m above the floor, 0.30 m to the right of the middle (TEO's: 1.25 m,
  0.24 m), upper arm 0.27 m (TEO's 0.30), forearm 0.33 m (0.28, elbow to the wrist's first
  joint), and 0.065 m more from there to the hand's joint (TEO's 0.025). With all joints at zero
  the arm hangs straight down, palm forward, as TEO's.
  The column stands behind the shoulder, out of the hanging arm's way; a beam above the shoulder
  holds it.

  Control: one position actuator per joint, named like its joint, with ctrlrange equal to the
  joint range; the links carry gravcomp="1" (gravity compensation in the joint controllers), the
  gains are TEO's classes'. The sites shoulder_point, elbow_point and wrist_point (and hand.xml's
  hand_point) are the points a skeleton tracker follows.

  scene_other_arm.xml includes this file, the world (world.xml) and its `home` keyframe: the hand
  where TEO's home keyframe has it, so the object starts at the same place in the same grasp.
-->
<mujoco model="other_arm">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="other">
      <joint type="hinge" limited="true"/>
      <geom group="1" material="arm_orange" density="900" condim="3" friction="1 0.005 0.0001"/>
      <site group="5" rgba="1 0.3 0.3 1" size="0.01"/>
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
        <geom type="cylinder" material="arm_grey"/>
      </default>
      <default class="finger">
        <geom type="capsule" size="0.009" material="arm_grey"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="arm_orange" rgba="0.95 0.5 0.1 1" specular="0.3" shininess="0.4"/>
    <material name="arm_grey" rgba="0.3 0.3 0.32 1" specular="0.2" shininess="0.3"/>
    <material name="marker_red" rgba="0.85 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <!-- The column and its beam: fixed to the world. -->
    <body name="base" childclass="other">
      <geom name="base_plate" type="cylinder" size="0.2 0.02" pos="-0.16 -0.3 0.02" material="arm_grey"/>
      <geom name="column" type="cylinder" size="0.06 0.67" pos="-0.16 -0.3 0.69" material="arm_grey"/>
      <geom name="beam" type="box" size="0.09 0.04 0.025" pos="-0.09 -0.3 1.385" material="arm_grey"/>
      <geom name="hanger" type="box" size="0.03 0.03 0.02" pos="0 -0.3 1.34" material="arm_grey"/>

      <body name="shoulder_pitch_link" pos="0 -0.3 1.28" gravcomp="1">
        <joint name="shoulder_pitch" class="shoulder" axis="0 -1 0" range="-0.8 2.8"/>
        <site name="shoulder_point"/>
        <geom name="shoulder_housing" class="motor_housing" fromto="0 0.045 0 0 -0.045 0" size="0.06"/>
        <body name="shoulder_roll_link" gravcomp="1">
          <joint name="shoulder_roll" class="shoulder" axis="-1 0 0" range="-0.4 1.7"/>
          <geom name="shoulder_ball" type="sphere" size="0.055" pos="0 0 -0.035"/>
          <body name="upper_arm" gravcomp="1">
            <joint name="shoulder_yaw" class="shoulder" axis="0 0 1" range="-2 2"/>
            <geom name="upper_arm" type="capsule" fromto="0 0 -0.07 0 0 -0.22" size="0.05"/>
            <body name="forearm" pos="0 0 -0.27" gravcomp="1">
              <joint name="elbow_pitch" class="elbow" axis="0 -1 0" range="0 2.5"/>
              <site name="elbow_point"/>
              <geom name="elbow_housing" class="motor_housing" fromto="0 0.05 0 0 -0.05 0" size="0.045"/>
              <geom name="forearm" type="capsule" fromto="0 0 -0.05 0 0 -0.29" size="0.035"/>
              <body name="wrist" pos="0 0 -0.33" gravcomp="1">
                <joint name="wrist_yaw" class="wrist" axis="0 0 1" range="-2 2"/>
                <site name="wrist_point"/>
                <geom name="wrist_housing" class="motor_housing" size="0.032 0.012"/>
                <body name="wrist_pitch_link" pos="0 0 -0.025" gravcomp="1">
                  <joint name="wrist_pitch" class="wrist" axis="0 -1 0" range="-1.6 1.6"/>
                  <geom name="wrist_pitch_housing" class="motor_housing" fromto="0 -0.025 0 0 0.025 0"
                        size="0.02" contype="0" conaffinity="0"/>
                  <body name="hand" pos="0 0 -0.04" gravcomp="1">
                    <joint name="wrist_roll" class="wrist" axis="0 0 1" range="-2.5 2.5"/>
                    <include file="hand.xml"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- The shoulder sits against the beam by design; links two apart overlap at their joints. -->
    <exclude body1="base" body2="shoulder_pitch_link"/>
    <exclude body1="base" body2="shoulder_roll_link"/>
    <exclude body1="shoulder_pitch_link" body2="upper_arm"/>
    <exclude body1="forearm" body2="wrist_pitch_link"/>
    <exclude body1="wrist" body2="hand"/>
  </contact>

  <actuator>
    <position name="shoulder_pitch" joint="shoulder_pitch" class="shoulder"/>
    <position name="shoulder_roll" joint="shoulder_roll" class="shoulder"/>
    <position name="shoulder_yaw" joint="shoulder_yaw" class="shoulder"/>
    <position name="elbow_pitch" joint="elbow_pitch" class="elbow"/>
    <position name="wrist_yaw" joint="wrist_yaw" class="wrist"/>
    <position name="wrist_pitch" joint="wrist_pitch" class="wrist"/>
    <position name="wrist_roll" joint="wrist_roll" class="wrist"/>
  </actuator>
</mujoco>
