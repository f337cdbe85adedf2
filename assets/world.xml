<!--
  The world around the arm: table, Kinect, lights, the tracked object, and the contacts and welds
  between the object and the hand. scene.xml includes it after the TEO-like arm (teo_arm.xml), and
  scene_other_arm.xml after the other arm (other_arm.xml): both arms name the bodies this file
  refers to (hand, wrist, forearm) alike. Each scene adds its own `home` keyframe. See scene.xml
  for the names code relies on.
-->
<mujoco model="cgda_world">

  <compiler angle="radian"/>

  <statistic center="0.4 0 0.9" extent="1.6"/>

  <visual>
    <headlight diffuse="0.5 0.5 0.5" ambient="0.25 0.25 0.25" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20" offwidth="1280" offheight="960"/>
    <quality shadowsize="4096"/>
  </visual>

  <default>
    <default class="furniture">
      <geom group="0" material="wood"/>
    </default>
    <default class="prop">
      <geom group="2" contype="0" conaffinity="0" material="kinect_black"/>
    </default>
    <default class="paint_tile">
      <geom type="box" group="0" rgba="0.05 0.8 0.1 1" contype="0" conaffinity="0" mass="0"/>
    </default>
  </default>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
    <material name="wood" rgba="0.62 0.45 0.3 1" specular="0.1" shininess="0.2"/>
    <material name="table_top" rgba="0.82 0.78 0.7 1" specular="0.1" shininess="0.2"/>
    <material name="kinect_black" rgba="0.08 0.08 0.08 1" specular="0.4"/>
    <material name="object_green" rgba="0.05 0.8 0.1 1" specular="0.2" shininess="0.3"/>
  </asset>

  <worldbody>
    <light name="key" directional="true" pos="1 -1 3" dir="-0.3 0.3 -1" diffuse="0.6 0.6 0.6"
           specular="0.2 0.2 0.2" castshadow="true"/>
    <light name="fill" directional="true" pos="2 1 2" dir="-0.7 -0.3 -0.6" diffuse="0.3 0.3 0.3"
           specular="0 0 0" castshadow="false"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane"/>

    <!-- Table in front of the robot, top surface at 0.75 m. -->
    <body name="table" pos="0.6 0 0" childclass="furniture">
      <geom name="table_top" type="box" size="0.35 0.55 0.02" pos="0 0 0.73" material="table_top"/>
      <geom name="table_leg_fl" type="box" size="0.025 0.025 0.355" pos="0.3 0.5 0.355"/>
      <geom name="table_leg_fr" type="box" size="0.025 0.025 0.355" pos="0.3 -0.5 0.355"/>
      <geom name="table_leg_bl" type="box" size="0.025 0.025 0.355" pos="-0.3 0.5 0.355"/>
      <geom name="table_leg_br" type="box" size="0.025 0.025 0.355" pos="-0.3 -0.5 0.355"/>
    </body>

    <!-- Kinect on a tripod on the far side of the table, facing the robot. -->
    <body name="kinect_mount" pos="1.8 -0.2 1.4" childclass="prop">
      <geom name="tripod_pole" type="cylinder" size="0.015 0.69" pos="0.05 0 -0.7"/>
      <geom name="tripod_foot" type="cylinder" size="0.15 0.01" pos="0.05 0 -1.39"/>
      <geom name="kinect_body" type="box" size="0.03 0.14 0.025" pos="0.04 0 0"/>
      <geom name="kinect_stand" type="box" size="0.02 0.03 0.02" pos="0.05 0 -0.04"/>
      <!-- Looks at (0.3, -0.2, 1.1): 1.5 m in front of the robot's chest, tilted down by 11 deg. -->
      <camera name="kinect" xyaxes="0 1 0 -0.1961 0 0.9806" fovy="43"/>
    </body>

    <!-- Front-right view of robot, table and Kinect, looking at (0.85, -0.1, 1.0). -->
    <camera name="overview" pos="1.45 -2.3 1.85" xyaxes="0.9648 0.2631 0 -0.0919 0.337 0.937" fovy="45"/>
    <!-- A close-up that keeps the tracked object in the middle of its view, from the front right. -->
    <camera name="closeup" mode="targetbody" target="object" pos="1.15 -0.95 1.45" fovy="40"/>

    <!-- The tracked object: a 0.12 x 0.08 x 0.04 m box of 0.2 kg. -->
    <body name="object" pos="0.036 -0.24 0.585" quat="0.5 0.5 0.5 0.5">
      <joint name="object_free" type="free"/>
      <geom name="object_geom" type="box" size="0.06 0.04 0.02" mass="0.2" material="object_green"
            condim="4" friction="1 0.01 0.001"/>
      <!-- Paint tiles (2 x 2 cm, 0.5 mm thick, no mass, no contacts) over the two faces the Kinect
           sees in the home pose: the top (+z, 6 x 4 tiles) and the side facing it (-y, 6 x 2).
           Painting blends their rgba from the object's green towards the paint's blue. -->
      <replicate count="6" offset="0.02 0 0">
        <replicate count="4" offset="0 0.02 0">
          <geom name="paint_top" class="paint_tile" size="0.01 0.01 0.0005" pos="-0.05 -0.03 0.0205"/>
        </replicate>
        <replicate count="2" offset="0 0 0.02">
          <geom name="paint_side" class="paint_tile" size="0.01 0.0005 0.01" pos="-0.05 -0.0405 -0.01"/>
        </replicate>
      </replicate>
    </body>

  </worldbody>

  <contact>
    <!-- The grasped object rests in the hand: no contacts between it and the hand or wrist. -->
    <exclude body1="hand" body2="object"/>
    <exclude body1="wrist" body2="object"/>
    <exclude body1="forearm" body2="object"/>
  </contact>

  <equality>
    <weld name="grasp" body1="hand" body2="object" relpose="0.036 0 -0.06 0.5 0.5 0.5 0.5"
          solref="0.005 1"/>
    <!-- Holds the released object still where it is (its relpose, the object's world pose, is set
         when an episode starts with the object fixed). -->
    <weld name="fixture" body1="world" body2="object" active="false" solref="0.005 1"/>
  </equality>

</mujoco>
