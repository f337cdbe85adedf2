<!--
  The hand every arm carries (teo_arm.xml, other_arm.xml; hand_mount.xml for robot files), included in their `hand` body after its
  joint: the palm and fingers, the spray nozzle on its back, and its sites. The `grip` site is the
  centre of the palm surface (a grasped object rests against the palm there; the scene's `grasp`
  weld holds it 0.036 m out along the palm normal and 0.06 m along the hand); the `nozzle` site is
  the nozzle's opening, its z axis the spray direction (out of the back of the hand); `hand_point`
  is the hand tip a skeleton tracker follows. Its geoms use the including arm's classes
  `motor_housing` and `finger` and its material `marker_red`.
-->
<mujoco model="hand">
  <geom name="wrist_knuckle" class="motor_housing" fromto="0 -0.03 0 0 0.03 0" size="0.018"/>
  <geom name="palm" type="box" size="0.015 0.04 0.045" pos="0 0 -0.06"/>
  <geom name="finger_index" class="finger" fromto="0.004 -0.03 -0.108 0.012 -0.03 -0.165"/>
  <geom name="finger_middle" class="finger" fromto="0.004 -0.01 -0.108 0.012 -0.01 -0.172"/>
  <geom name="finger_ring" class="finger" fromto="0.004 0.01 -0.108 0.012 0.01 -0.167"/>
  <geom name="finger_little" class="finger" fromto="0.004 0.03 -0.108 0.012 0.03 -0.155"/>
  <geom name="thumb" class="finger" fromto="0.008 -0.045 -0.035 0.03 -0.05 -0.08"/>
  <geom name="nozzle" type="cylinder" fromto="-0.015 0 -0.06 -0.04 0 -0.06" size="0.008"
        material="marker_red"/>
  <site name="grip" pos="0.015 0 -0.06" size="0.01"/>
  <site name="nozzle" pos="-0.041 0 -0.06" zaxis="-1 0 0" size="0.005"/>
  <site name="hand_point" pos="0.012 0 -0.172" size="0.01"/>
</mujoco>
