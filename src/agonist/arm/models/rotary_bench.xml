<!--
  The 1-DoF rotary bench of paper 001 (Tiseo et al., "Bio-mimetic Adaptive Force/Position Control
  Using Fractal Impedance"): a rotary inertia I = 10 kg m^2 about a vertical axis,
  driven by an ideal torque source (an unlimited motor), with ideal angle and torque sensors.
  The environment (a welded spring-damper, or a unilateral hard stop in front of it) is not in
  this file: agonist.sim adds it as a JointSpringDamper on joint "axis".

  Sources: I = 10 kg m^2 from paper 001 sec. IV. The disc's radius (0.2 m) and
  thickness only shape the drawing: its inertia is given explicitly. No gravity torque acts
  (vertical axis), no friction, no armature. Timestep 0.25 ms (1 ms control / 4); the loop
  changes it for other rates.
-->
<mujoco model="rotary_bench">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast"/>
  <worldbody>
    <body name="wheel">
      <joint name="axis" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <inertial pos="0 0 0" mass="500" diaginertia="5 5 10"/>
      <geom name="disc" type="cylinder" size="0.2 0.02" contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
      <site name="handle" pos="0.2 0 0" size="0.01"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="axis" joint="axis" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
