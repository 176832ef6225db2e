<!--
  The planar 3-link arm of paper 002 (Hermus et al., "Exploiting Redundancy to Facilitate Physical
  Interaction", IEEE T-RO 2022), Appendix B: three thin rods of length 1/3 m and mass
  1/3 kg each, centre of mass at mid-length, inertia about it I_c = m l^2 / 12 = 1/324 kg m^2,
  moving in the horizontal plane (hinge axes along z, so gravity does no work), base at the
  origin. The end-effector is the site "tip" at the far end of link 3.

  Sources: lengths and masses from paper 002 Appendix B (Table IV's setup); I_c is the thin-rod
  formula. The rods' thickness (the capsules' 1 cm radius) only shapes the drawing: inertia is
  given explicitly and the rods do not collide. No joint limits (none in the paper), no friction,
  no armature. Motors are unlimited ideal torque sources. Timestep 0.25 ms.
-->
<mujoco model="planar_3link">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast"/>
  <default>
    <joint type="hinge" axis="0 0 1" damping="0" armature="0"/>
    <geom type="capsule" size="0.01" contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
  </default>
  <worldbody>
    <body name="link1">
      <joint name="joint1"/>
      <inertial pos="0.1666666666666667 0 0" mass="0.3333333333333333"
                diaginertia="1e-9 0.0030864197530864196 0.0030864197530864196"/>
      <geom fromto="0 0 0 0.3333333333333333 0 0"/>
      <body name="link2" pos="0.3333333333333333 0 0">
        <joint name="joint2"/>
        <inertial pos="0.1666666666666667 0 0" mass="0.3333333333333333"
                  diaginertia="1e-9 0.0030864197530864196 0.0030864197530864196"/>
        <geom fromto="0 0 0 0.3333333333333333 0 0"/>
        <body name="link3" pos="0.3333333333333333 0 0">
          <joint name="joint3"/>
          <inertial pos="0.1666666666666667 0 0" mass="0.3333333333333333"
                    diaginertia="1e-9 0.0030864197530864196 0.0030864197530864196"/>
          <geom fromto="0 0 0 0.3333333333333333 0 0"/>
          <site name="tip" pos="0.3333333333333333 0 0" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="joint1" joint="joint1" gear="1" ctrllimited="false"/>
    <motor name="joint2" joint="joint2" gear="1" ctrllimited="false"/>
    <motor name="joint3" joint="joint3" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
