<!--
  cgda-gym scene: the TEO-like upper body (teo_arm.xml) behind a table, holding the tracked
  object, watched by a Kinect-like camera from the far side of the table.

  Names code relies on:
    cameras   kinect (the observing sensor, fovy 43 deg = Kinect v1 vertical field of view; use a
              4:3 image, e.g. 640x480: 55.4 deg across with square pixels, the Kinect's nominal 57), overview (for videos)
    bodies    object (free joint object_free, box geom object_geom, paint tiles paint_top*, paint_side*),
              table (geom table_top)
    equality  grasp: weld of object to hand, active by default (deactivate to release);
              fixture: weld of object to world, inactive by default (holds a released object still)
    keyframe  home: arm bent, object in the hand over the middle of the table, in view of kinect

  The weld's relpose is the grasp: object centre 0.036 m from the hand frame along the palm normal
  (resting on the palm, 0.021 m out from the `grip` site) and 0.06 m along the hand; its 0.12 m
  edge lies across the palm, its 0.08 m edge along the fingers and its 0.04 m thickness along the
  palm normal. The object's body pose below is that same grasp at qpos0 (arm hanging), so a reset
  to qpos0 also satisfies the weld; use the `home` keyframe to start a task.

  Contacts: the robot collides with the table and with its own trunk; the grasped object does not
  collide with the hand, wrist or forearm that hold it. All angles are in radians.
-->
<mujoco model="cgda_scene">
  <include file="teo_arm.xml"/>
  <include file="world.xml"/>
  <keyframe>
    <!-- Arm bent, palm up and tilted towards the Kinect, object 0.32 m above the table at
         (0.419, -0.249, 1.071). qpos: the six arm joints, then object_free (position, quaternion)
         at the grasp pose of the `grasp` weld for this arm pose. From here the object can follow
         a 0.30 m circle centred on this point in the y-z, x-y or x-z plane, or move 0.30 m to the
         robot's right (-y) or up, with the wrist held still and no collision; forward (+x) the
         arm reaches only about 0.23 m. wrist_yaw turns the object by +-90 deg about the forearm. -->
    <key name="home"
         qpos="0.22 0.19 0.11 1.7 0 -0.7
               0.419234 -0.249492 1.071365 0.681513 0.049569 0.202989 0.701341"
         ctrl="0.22 0.19 0.11 1.7 0 -0.7"/>
  </keyframe>
</mujoco>
