<!--
  Cleo 1.1 ornithopter (MTech thesis "Free Flight Simulation of a Flapping Wing
  UAV", IIT Kanpur 2019): structure only.

  This file holds the kinematic tree, joint axes, actuator types, drawing
  classes and the camera. Every number of the vehicle (masses, inertias, hinge
  offsets, tail arm, servo gains, the wing and tail planforms) lives in
  cleo11.toml and is set by fwuav_mj.model.build_spec() through MjSpec when the
  model is loaded; nothing here restates them. Load the model with
  fwuav_mj.model.build_model(), not by compiling this file alone.

  Frames (MuJoCo/ROS): world x forward, y left, z up; fuselage x nose, y left
  wing, z up. Its origin is the whole-vehicle centre of mass at phi_w = 0.
  Wing frames have their origin at the hinge on the quarter-chord line; both
  hinge axes make phi_w > 0 wing-up (the right axis is mirrored).
-->
<mujoco model="cleo11">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="cleo11">
      <joint limited="false" damping="0" armature="0"/>
      <geom contype="0" conaffinity="0"/>
      <default class="visual">
        <geom group="2" density="0"/>
      </default>
      <default class="flap">
        <joint type="hinge"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="membrane" rgba="0.95 0.55 0.15 0.85"/>
    <material name="body" rgba="0.25 0.27 0.30 1"/>
    <material name="tail_film" rgba="0.20 0.45 0.85 0.85"/>
  </asset>

  <worldbody>
    <body name="fuselage" childclass="cleo11">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="-1.6 -1.6 0.8" xyaxes="0.707 -0.707 0 0.3 0.3 0.9"/>
      <geom name="fuselage_body" class="visual" type="capsule" material="body"/>
      <geom name="tail_boom" class="visual" type="capsule" material="body"/>
      <site name="imu"/>
      <body name="wing_left">
        <joint name="flap_left" class="flap" axis="1 0 0"/>
        <geom name="wing_left_membrane" class="visual" type="mesh" mesh="wing_left" material="membrane"/>
      </body>
      <body name="wing_right">
        <joint name="flap_right" class="flap" axis="-1 0 0"/>
        <geom name="wing_right_membrane" class="visual" type="mesh" mesh="wing_right" material="membrane"/>
      </body>
      <body name="tail">
        <!-- axis -y: a positive tail angle is trailing edge down / nose up. -->
        <joint name="tail_pitch" type="hinge" axis="0 -1 0"/>
        <geom name="tail_plate" class="visual" type="mesh" mesh="tail" material="tail_film"/>
        <!-- The fin turned as a whole about its vertical hinge at the tail hinge (beyond the thesis);
             axis +z: a positive rudder swings its trailing edge right, pushing the tail left and the nose right. -->
        <body name="rudder">
          <joint name="rudder" type="hinge" axis="0 0 1"/>
          <geom name="fin_plate" class="visual" type="mesh" mesh="fin" material="tail_film"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Position servos track phi_w(t); velocity terms track d phi_w / dt. -->
    <position name="flap_left" joint="flap_left"/>
    <velocity name="flap_left_rate" joint="flap_left"/>
    <position name="flap_right" joint="flap_right"/>
    <velocity name="flap_right_rate" joint="flap_right"/>
    <position name="tail_pitch" joint="tail_pitch"/>
    <position name="rudder" joint="rudder"/>
  </actuator>

  <sensor>
    <!-- The whole vehicle's centre-of-mass velocity (the fuselage is the free body): with it MuJoCo's
         sensor stage computes d.subtree_linvel each step, before the control callback that records it. -->
    <subtreelinvel name="vehicle_linvel" body="fuselage"/>
  </sensor>
</mujoco>
