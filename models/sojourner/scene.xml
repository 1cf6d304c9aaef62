<!-- Sojourner on a plane. As for Moonraker, the simulator tilts gravity by the slope about x,
     g (0, -sin alpha, -cos alpha), or replaces the plane by a heightfield (moonraker run
     --terrain); the value here is 0 deg. -->
<mujoco model="sojourner scene">
  <include file="sojourner.xml"/>

  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.80665"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <asset>
    <texture type="2d" name="regolith" builtin="flat" mark="random" random="0.05" width="256" height="256"
             rgb1="0.72 0.52 0.38" rgb2="0.72 0.52 0.38" markrgb="0.5 0.35 0.25"/>
    <material name="regolith" texture="regolith" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="0 0 0.05" material="regolith" condim="1" friction="0 0 0"
          contype="1" conaffinity="1"/>
  </worldbody>
</mujoco>
