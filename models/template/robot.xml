<!-- TEMPLATE: a rover for moonraker_mj. Copy this folder, then change what is marked CHANGE.
     The rules the simulator checks (docs/bring-your-rover.md):
       * one body under the world with a free joint: the rover's body;
       * each wheel a body whose ORIGIN IS THE WHEEL CENTRE, turning on one hinge joint there,
         with one frictionless collision geom (condim="1" friction="0 0 0"), a sphere (one
         contact, best) or a cylinder, centred there; its centre of mass there too;
       * a <velocity> servo on each driven wheel's hinge (for --input velocity);
       * a contact sensor soil_<wheel body> per wheel (the simulator adds it if missing; a
         loop of your own with moonraker_mj.sim.Terrain needs it in the file);
       * passive joints (hinge or slide) between the body and a wheel are allowed: rockers,
         bogies, a differential as a joint <equality>.
     Units SI, angles in radians. Frames: x forward, y left, z up. -->
<mujoco model="template">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="rover">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <geom group="3" condim="1" friction="0 0 0" contype="1" conaffinity="0" density="0" solref="0.01 1"/>
      </default>
      <default class="wheel_hinge">
        <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
      </default>
      <default class="wheel_servo">
        <velocity kv="1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- CHANGE: the body's height at rest (wheel radius - wheel centre z below the body) -->
    <body name="chassis" pos="0 0 0.15" childclass="rover">
      <freejoint name="root"/>
      <!-- CHANGE: mass and principal inertias of the body (without the wheels) -->
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.13 0.14 0.22"/>
      <geom class="visual" type="box" size="0.20 0.18 0.06" rgba="0.8 0.8 0.8 1"/>
      <geom name="belly" class="collision" type="box" size="0.20 0.18 0.06"/>

      <!-- CHANGE: wheel centres; a body name starting with "wheel" is found without listing it -->
      <body name="wheel_fl" pos="0.19 0.24 -0.06">
        <joint name="wheel_fl" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.001 0.0015 0.001"/>
        <geom class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_fl" class="collision" type="sphere" size="0.09"/>
      </body>
      <body name="wheel_rl" pos="-0.17 0.24 -0.06">
        <joint name="wheel_rl" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.001 0.0015 0.001"/>
        <geom class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_rl" class="collision" type="sphere" size="0.09"/>
      </body>
      <body name="wheel_rr" pos="-0.17 -0.24 -0.06">
        <joint name="wheel_rr" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.001 0.0015 0.001"/>
        <geom class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_rr" class="collision" type="sphere" size="0.09"/>
      </body>
      <body name="wheel_fr" pos="0.19 -0.24 -0.06">
        <joint name="wheel_fr" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.001 0.0015 0.001"/>
        <geom class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_fr" class="collision" type="sphere" size="0.09"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="wheel_fl" class="wheel_servo" joint="wheel_fl"/>
    <velocity name="wheel_rl" class="wheel_servo" joint="wheel_rl"/>
    <velocity name="wheel_rr" class="wheel_servo" joint="wheel_rr"/>
    <velocity name="wheel_fr" class="wheel_servo" joint="wheel_fr"/>
  </actuator>

  <sensor>
    <contact name="soil_wheel_fl" body1="wheel_fl" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rl" body1="wheel_rl" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rr" body1="wheel_rr" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_fr" body1="wheel_fr" data="found force pos" reduce="netforce"/>
  </sensor>

  <keyframe>
    <!-- CHANGE: at rest on flat ground, the wheels touching z = 0 (qpos: body x y z, quaternion, joints) -->
    <key name="home" qpos="0 0 0.15 1 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
