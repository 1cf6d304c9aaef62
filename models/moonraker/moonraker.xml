<!-- HAKUTO Moonraker (PFM2), 5-body rigid model: main body + four velocity-driven wheels.
     Robot only (no ground); scene.xml includes it. Units SI, angles in radians.
     Sources of every number: README.md (model card). Frames: x forward, y left, z up. -->
<mujoco model="moonraker">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="moonraker">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <!-- frictionless (condim 1): the contact carries only the normal load; the
             terramechanics wrench replaces friction -->
        <geom group="3" condim="1" friction="0 0 0" contype="1" conaffinity="0" density="0"
              solref="0.01 1"/>
      </default>
      <default class="wheel_hinge">
        <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
      </default>
      <default class="wheel_servo">
        <!-- velocity servo tau = kv (omega_cmd - omega); no force range, so implicitfast
             integrates its damping implicitly (the wheel-spin mode is stiff) -->
        <velocity kv="1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="chassis" pos="0 0 0.15" childclass="moonraker">
      <freejoint name="root"/>
      <!-- Table 2: main body 5.24 kg, principal inertias 0.138 0.142 0.230 kg m^2 at the origin -->
      <inertial pos="0 0 0" mass="5.24" diaginertia="0.138 0.142 0.230"/>
      <geom name="chassis_visual" class="visual" type="box" size="0.20 0.18 0.06" rgba="0.85 0.85 0.88 1"/>
      <geom name="belly" class="collision" type="box" size="0.20 0.18 0.06"/>
      <site name="imu" pos="0 0 0" size="0.01"/>

      <!-- Table 3: wheel centres; numbering of the thesis: 1 FL, 2 RL, 3 RR, 4 FR -->
      <body name="wheel_fl" pos="0.19 0.24 -0.06">
        <joint name="wheel_fl" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.422" diaginertia="0.00100 0.00154 0.00100"/>
        <geom name="wheel_fl_visual" class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_fl" class="collision" type="sphere" size="0.09"/>
        <site name="wheel_fl_center" pos="0 0 0" size="0.1" rgba="0 0 0 0"/>
      </body>
      <body name="wheel_rl" pos="-0.17 0.24 -0.06">
        <joint name="wheel_rl" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.422" diaginertia="0.00100 0.00154 0.00100"/>
        <geom name="wheel_rl_visual" class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_rl" class="collision" type="sphere" size="0.09"/>
        <site name="wheel_rl_center" pos="0 0 0" size="0.1" rgba="0 0 0 0"/>
      </body>
      <body name="wheel_rr" pos="-0.17 -0.24 -0.06">
        <joint name="wheel_rr" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.422" diaginertia="0.00100 0.00154 0.00100"/>
        <geom name="wheel_rr_visual" class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_rr" class="collision" type="sphere" size="0.09"/>
        <site name="wheel_rr_center" pos="0 0 0" size="0.1" rgba="0 0 0 0"/>
      </body>
      <body name="wheel_fr" pos="0.19 -0.24 -0.06">
        <joint name="wheel_fr" class="wheel_hinge"/>
        <inertial pos="0 0 0" mass="0.422" diaginertia="0.00100 0.00154 0.00100"/>
        <geom name="wheel_fr_visual" class="visual" type="cylinder" size="0.09 0.04" zaxis="0 1 0" rgba="0.2 0.2 0.2 1"/>
        <geom name="wheel_fr" class="collision" type="sphere" size="0.09"/>
        <site name="wheel_fr_center" pos="0 0 0" size="0.1" rgba="0 0 0 0"/>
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
    <!-- normal load of each wheel: sum of the contact normal forces inside the site sphere -->
    <touch name="load_fl" site="wheel_fl_center"/>
    <touch name="load_rl" site="wheel_rl_center"/>
    <touch name="load_rr" site="wheel_rr_center"/>
    <touch name="load_fr" site="wheel_fr_center"/>
    <!-- each wheel's soil contact (moonraker_mj.sim): net contact force (load and ground normal) and point -->
    <contact name="soil_wheel_fl" body1="wheel_fl" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rl" body1="wheel_rl" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rr" body1="wheel_rr" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_fr" body1="wheel_fr" data="found force pos" reduce="netforce"/>
    <framequat name="chassis_quat" objtype="body" objname="chassis"/>
    <gyro name="chassis_gyro" site="imu"/>
  </sensor>

  <keyframe>
    <!-- at rest on flat ground, wheel spheres touching the plane z = 0 -->
    <key name="home" qpos="0 0 0.15 1 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
