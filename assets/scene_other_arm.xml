<!--
  cgda-gym scene of the `other-arm` variant: the seven-joint arm of other_arm.xml in the world of
  world.xml (table, Kinect, object, the grasp weld), with its own `home` keyframe. Names code relies
  on are scene.xml's; the arm's joints are other_arm.xml's (seven, TEO's six names and wrist_roll).
-->
<mujoco model="cgda_scene_other_arm">
  <include file="other_arm.xml"/>
  <include file="world.xml"/>
  <keyframe>
    <!-- The hand where scene.xml's home keyframe has TEO's (to 2e-7 m and 7e-7 rad, by inverse
         kinematics of the seven joints started from TEO's home angles and three other guesses; the arm
         is redundant there, and this is the most exact of the four solutions, written to 6
         decimals), so the object starts in the same grasp at the same place:
         (0.419, -0.249, 1.071). qpos: the seven arm joints, then object_free as in scene.xml. -->
    <key name="home"
         qpos="-0.124551 0.003456 0.131220 1.869280 0.265567 -0.552113 -0.042836
               0.419234 -0.249492 1.071365 0.681513 0.049569 0.202989 0.701341"
         ctrl="-0.124551 0.003456 0.131220 1.869280 0.265567 -0.552113 -0.042836"/>
  </keyframe>
</mujoco>
