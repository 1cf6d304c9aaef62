<!-- TEMPLATE scene: the robot on a frictionless plane. The simulator tilts gravity for --slope
     and replaces the plane geom(s) of the world by a heightfield for --terrain. -->
<mujoco model="template scene">
  <include file="robot.xml"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.80665"/>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="0 0 0.05" rgba="0.8 0.7 0.5 1" condim="1" friction="0 0 0"
          contype="1" conaffinity="1"/>
  </worldbody>
</mujoco>
