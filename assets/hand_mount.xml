<!--
  cgda-gym's hand alone (hand.xml in a body `hand` with the classes and materials it uses), for the
  robots of robot files (cgda_gym.world.robot): composition mounts this body on the body a robot
  file names as the one that holds the object, so that every robot has the same palm, grasp site,
  spray nozzle and hand_point as the TEO-like arm. It has no joint: the arm's wrist turns it.
-->
<mujoco model="cgda_hand">
  <compiler angle="radian"/>

  <default>
    <default class="cgda_hand">
      <geom group="1" material="cgda_hand_grey" density="900" condim="3" friction="1 0.005 0.0001"/>
      <site group="5" rgba="1 0.3 0.3 1" size="0.01"/>
      <default class="motor_housing">
        <geom type="cylinder" material="cgda_hand_grey"/>
      </default>
      <default class="finger">
        <geom type="capsule" size="0.009" material="cgda_hand_grey"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="cgda_hand_grey" rgba="0.3 0.3 0.32 1" specular="0.2" shininess="0.3"/>
    <material name="marker_red" rgba="0.85 0.05 0.05 1"/>
  </asset>

  <worldbody>
    <body name="hand" childclass="cgda_hand" gravcomp="1">
      <include file="hand.xml"/>
    </body>
  </worldbody>
</mujoco>
