<!-- Moonraker on a slope. The ground stays the plane z = 0 and gravity is tilted by the
     slope angle alpha about x: g (0, -sin alpha, -cos alpha). The world frame is then the
     horizon frame of the thesis: x_h along the traverse, y_h up-slope, z_h normal.
     The slope is set per run (moonraker_mj.sim.scene); the value here is 0 deg. -->
<mujoco model="moonraker scene">
  <include file="moonraker.xml"/>

  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.80665"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <asset>
    <texture type="2d" name="sand" builtin="flat" mark="random" random="0.05" width="256" height="256"
             rgb1="0.82 0.72 0.52" rgb2="0.82 0.72 0.52" markrgb="0.6 0.5 0.35"/>
    <material name="sand" texture="sand" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="0 0 0.05" material="sand" condim="1" friction="0 0 0"
          contype="1" conaffinity="1"/>
  </worldbody>
</mujoco>
