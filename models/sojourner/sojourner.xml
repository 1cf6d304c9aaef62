<!-- NASA/JPL Sojourner (Mars Pathfinder microrover, 1997): six wheels on a rocker-bogie
     suspension with a differential between the two rockers. Robot only (no ground);
     scene.xml includes it. Units SI, angles in radians. Sources and grades of every
     number: README.md (model card). Frames: x forward, y left, z up; the chassis origin is
     the centre of its box (0.205 m above flat ground at the home pose). -->
<mujoco model="sojourner">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="sojourner">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <!-- frictionless (condim 1): the contact carries only the normal load; the
             terramechanics wrench replaces friction -->
        <geom group="3" condim="1" friction="0 0 0" contype="1" conaffinity="0" density="0" solref="0.01 1"/>
      </default>
      <default class="wheel_hinge">
        <joint type="hinge" axis="0 1 0" damping="0" armature="0"/>
      </default>
      <default class="suspension">
        <!-- passive pivots, no springs (JPL: the joints conform to the ground) -->
        <joint type="hinge" axis="0 1 0" damping="0" armature="0.001" limited="true"/>
      </default>
      <default class="wheel_servo">
        <!-- velocity servo tau = kv (omega_cmd - omega), no force range (implicit damping) -->
        <velocity kv="1000"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="chassis" pos="0 0 0.205" childclass="sojourner">
      <freejoint name="root"/>
      <!-- the warm electronics box and its payload: 8.8 kg of the 11.5 kg (estimated split) -->
      <inertial pos="0 0 0" mass="8.8" diaginertia="0.0825 0.165 0.2145"/>
      <geom name="chassis_visual" class="visual" type="box" size="0.225 0.15 0.075" rgba="0.80 0.78 0.70 1"/>
      <geom name="panel_visual" class="visual" type="box" pos="0 0 0.077" size="0.24 0.17 0.002" rgba="0.15 0.18 0.35 1"/>
      <geom name="belly" class="collision" type="box" size="0.225 0.15 0.075"/>
      <site name="imu" pos="0 0 0" size="0.01"/>

      <!-- left side: rocker pivot on the body, rear wheel on the rocker, bogie (front and middle wheels) ahead -->
      <body name="rocker_left" pos="0 0.205 -0.06">
        <joint name="rocker_left" class="suspension" range="-0.6 0.6"/>
        <inertial pos="-0.06 0 -0.04" mass="0.35" diaginertia="0.0000379 0.0046929 0.0046783"/>
        <geom class="visual" type="capsule" fromto="0 0 0 -0.25 0 -0.08" size="0.01" rgba="0.6 0.6 0.62 1"/>
        <geom class="visual" type="capsule" fromto="0 0 0 0.125 0 -0.04" size="0.01" rgba="0.6 0.6 0.62 1"/>
        <body name="wheel_lr" pos="-0.25 0 -0.08">
          <joint name="wheel_lr" class="wheel_hinge"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
          <geom name="wheel_lr_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
          <geom name="wheel_lr" class="collision" type="sphere" size="0.065"/>
        </body>
        <body name="bogie_left" pos="0.125 0 -0.04">
          <joint name="bogie_left" class="suspension" range="-0.8 0.8"/>
          <inertial pos="0 0 -0.02" mass="0.25" diaginertia="0.0000271 0.0015375 0.0015271"/>
          <geom class="visual" type="capsule" fromto="0.125 0 -0.04 -0.125 0 -0.04" size="0.008" rgba="0.6 0.6 0.62 1"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.04" size="0.008" rgba="0.6 0.6 0.62 1"/>
          <body name="wheel_lf" pos="0.125 0 -0.04">
            <joint name="wheel_lf" class="wheel_hinge"/>
            <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
            <geom name="wheel_lf_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
            <geom name="wheel_lf" class="collision" type="sphere" size="0.065"/>
          </body>
          <body name="wheel_lm" pos="-0.125 0 -0.04">
            <joint name="wheel_lm" class="wheel_hinge"/>
            <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
            <geom name="wheel_lm_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
            <geom name="wheel_lm" class="collision" type="sphere" size="0.065"/>
          </body>
        </body>
      </body>

      <!-- right side: the mirror image -->
      <body name="rocker_right" pos="0 -0.205 -0.06">
        <joint name="rocker_right" class="suspension" range="-0.6 0.6"/>
        <inertial pos="-0.06 0 -0.04" mass="0.35" diaginertia="0.0000379 0.0046929 0.0046783"/>
        <geom class="visual" type="capsule" fromto="0 0 0 -0.25 0 -0.08" size="0.01" rgba="0.6 0.6 0.62 1"/>
        <geom class="visual" type="capsule" fromto="0 0 0 0.125 0 -0.04" size="0.01" rgba="0.6 0.6 0.62 1"/>
        <body name="wheel_rr" pos="-0.25 0 -0.08">
          <joint name="wheel_rr" class="wheel_hinge"/>
          <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
          <geom name="wheel_rr_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
          <geom name="wheel_rr" class="collision" type="sphere" size="0.065"/>
        </body>
        <body name="bogie_right" pos="0.125 0 -0.04">
          <joint name="bogie_right" class="suspension" range="-0.8 0.8"/>
          <inertial pos="0 0 -0.02" mass="0.25" diaginertia="0.0000271 0.0015375 0.0015271"/>
          <geom class="visual" type="capsule" fromto="0.125 0 -0.04 -0.125 0 -0.04" size="0.008" rgba="0.6 0.6 0.62 1"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.04" size="0.008" rgba="0.6 0.6 0.62 1"/>
          <body name="wheel_rf" pos="0.125 0 -0.04">
            <joint name="wheel_rf" class="wheel_hinge"/>
            <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
            <geom name="wheel_rf_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
            <geom name="wheel_rf" class="collision" type="sphere" size="0.065"/>
          </body>
          <body name="wheel_rm" pos="-0.125 0 -0.04">
            <joint name="wheel_rm" class="wheel_hinge"/>
            <inertial pos="0 0 0" mass="0.25" diaginertia="0.0003661 0.0005281 0.0003661"/>
            <geom name="wheel_rm_visual" class="visual" type="cylinder" size="0.065 0.035" zaxis="0 1 0" rgba="0.55 0.55 0.55 1"/>
            <geom name="wheel_rm" class="collision" type="sphere" size="0.065"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- the differential: relative to the body the rockers turn opposite ways, so the body
         keeps the mean pitch of the two rockers -->
    <joint name="differential" joint1="rocker_right" joint2="rocker_left" polycoef="0 -1 0 0 0"/>
  </equality>

  <actuator>
    <velocity name="wheel_lf" class="wheel_servo" joint="wheel_lf"/>
    <velocity name="wheel_lm" class="wheel_servo" joint="wheel_lm"/>
    <velocity name="wheel_lr" class="wheel_servo" joint="wheel_lr"/>
    <velocity name="wheel_rr" class="wheel_servo" joint="wheel_rr"/>
    <velocity name="wheel_rm" class="wheel_servo" joint="wheel_rm"/>
    <velocity name="wheel_rf" class="wheel_servo" joint="wheel_rf"/>
  </actuator>

  <sensor>
    <!-- each wheel's soil contact: net contact force (its load and the ground's normal) and point -->
    <contact name="soil_wheel_lf" body1="wheel_lf" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_lm" body1="wheel_lm" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_lr" body1="wheel_lr" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rr" body1="wheel_rr" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rm" body1="wheel_rm" data="found force pos" reduce="netforce"/>
    <contact name="soil_wheel_rf" body1="wheel_rf" data="found force pos" reduce="netforce"/>
    <framequat name="chassis_quat" objtype="body" objname="chassis"/>
    <gyro name="chassis_gyro" site="imu"/>
  </sensor>

  <keyframe>
    <!-- at rest on flat ground: wheel spheres touching z = 0, suspension straight -->
    <key name="home" qpos="0 0 0.205 1 0 0 0 0 0 0 0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
