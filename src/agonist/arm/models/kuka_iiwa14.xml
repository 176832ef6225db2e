<!--
  KUKA LBR iiwa 14 R820 - agonist's own MJCF model (no meshes), written by hand for this project.

  Sources of every number
  ~~~~~~~~~~~~~~~~~~~~~~~
  [M] MuJoCo Menagerie, kuka_iiwa_14/iiwa14.xml (BSD-3-Clause, Google DeepMind and contributors),
      itself derived from Drake's iiwa14_spheres_dense_collision.urdf (RobotLocomotion/drake,
      manipulation/models/iiwa_description). Taken from it, numerically unchanged: every body
      offset and orientation (pos, quat), the joint axes (z of each link frame) and ranges, and
      every link mass, centre of mass and (diagonal) inertia, base included. The project's tests
      check that frame placements, masses and inertias agree with [M] to 1e-9.
  [K] KUKA, "LBR iiwa" brochure / technical data (as tabulated in Drake's iiwa_description
      README): maximum joint torques A1..A7 = 320, 320, 176, 176, 110, 40, 40 N m; joint ranges
      +-170, +-120, +-170, +-120, +-170, +-120, +-175 deg (= the ranges of [M]); flange 126 mm
      beyond the A6 axis. The actuator ctrlrange below is [K].
  [S] paper 002 (Hermus et al.), Table III: its joint damping with damping ratios of
      0.32-0.42 implies about 0.01-0.02 kg m^2 at joint 7 (reflected rotor inertia).

  Armature (reflected rotor inertia) - a documented ESTIMATE, not a measured value
  ~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~
  KUKA publishes no rotor inertias. We anchor joint 7 at 0.015 kg m^2 (middle of [S]) and scale
  the other joints in proportion to their torque rating [K] (the rotor inertia of a frameless
  torque motor grows roughly with its torque; the gear ratio is similar on all axes):
  0.015 / 40 N m = 3.75e-4 kg m^2 per N m, giving 0.12, 0.12, 0.066, 0.066, 0.04125, 0.015, 0.015.
  [M] has no armature; this is the one deliberate dynamic difference from it (tests compare
  masses and inertias of the links, not armature).

  Other modelling choices (no source needed, stated so they can be changed knowingly)
  - damping 0 and no friction on every joint: the controllers add damping.
  - Frames (bodies and sites) are named so that Pinocchio's buildModelFromMJCF creates frames of
    the same names: bodies base, link1..link7 (BODY frames), joints joint1..joint7 (JOINT frames),
    sites "elbow" (origin of link4, on the A4 axis) and "flange" (tool flange of link7, 45 mm
    beyond the link7 origin = the attachment_site of [M]) become OP_FRAMEs.
  - Integrator implicitfast at 0.25 ms: as cheap as Euler, and stable for any joint damping or
    velocity-dependent actuator the simulation layer may add. The controller's own damping is
    computed outside MuJoCo from sampled velocities and held for a control period, so the
    implicit integrator does not smooth the sampled-data behaviour.

  Contact setup
  - All arm settings live in the default class "arm" (childclass of the base), so geoms,
    joints and sites that the simulation layer adds keep MuJoCo's defaults.
  - Every link collision geom has contype="1" conaffinity="0": two arm geoms never collide
    (1 & 0 = 0 both ways), so adjacent links (whose capsules overlap at the joints) and the
    rest of the arm do not self-collide. An external geom collides with the arm when its
    conaffinity has bit 0 set, e.g. MuJoCo's default contype="1" conaffinity="1".
  - Capsules are coarse hulls of the real links (radius 5-8 cm), sized to cover the collision
    spheres of [M]; the base is static, so it only matters for visualisation.
-->
<mujoco model="kuka_iiwa14">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint type="hinge" axis="0 0 1" limited="true" damping="0" frictionloss="0"/>
      <geom type="capsule" contype="1" conaffinity="0" group="3" rgba="1 0.42 0.04 0.5"/>
      <site size="0.005" group="4" rgba="1 0 0 1"/>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="arm">
      <inertial pos="-0.1 0 0.07" mass="5" diaginertia="0.05 0.06 0.03"/>
      <geom name="base_collision" fromto="0 0 0.03 0 0 0.12" size="0.11"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial pos="0 -0.03 0.12" mass="5.76" diaginertia="0.0333 0.033 0.0123"/>
        <joint name="joint1" range="-2.96706 2.96706" armature="0.12"/>
        <geom name="link1_collision" fromto="0 0 0 0 -0.035 0.12" size="0.08"/>
        <body name="link2" pos="0 0 0.2025" quat="0 0 1 1">
          <inertial pos="0.0003 0.059 0.042" mass="6.35" diaginertia="0.0305 0.0304 0.011"/>
          <joint name="joint2" range="-2.0944 2.0944" armature="0.12"/>
          <geom name="link2_collision" fromto="0 0 0.02 0 0.17 0.01" size="0.085"/>
          <body name="link3" pos="0 0.2045 0" quat="0 0 1 1">
            <inertial pos="0 0.03 0.13" mass="3.5" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" range="-2.96706 2.96706" armature="0.066"/>
            <geom name="link3_collision" fromto="0 0.01 0.04 0 0.04 0.2" size="0.07"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial pos="0 0.067 0.034" mass="3.5" diaginertia="0.017 0.0164 0.006"/>
              <joint name="joint4" range="-2.0944 2.0944" armature="0.066"/>
              <site name="elbow" pos="0 0 0"/>
              <geom name="link4_collision" fromto="0 0.01 0.045 0 0.175 0.01" size="0.075"/>
              <body name="link5" pos="0 0.1845 0" quat="0 0 1 1">
                <inertial pos="0.0001 0.021 0.076" mass="3.5" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" range="-2.96706 2.96706" armature="0.04125"/>
                <geom name="link5_collision" fromto="0 0.01 0.035 0 0.06 0.18" size="0.06"/>
                <body name="link6" pos="0 0 0.2155" quat="1 1 0 0">
                  <inertial pos="0 0.0006 0.0004" mass="1.8" diaginertia="0.0049 0.0047 0.0036"/>
                  <joint name="joint6" range="-2.0944 2.0944" armature="0.015"/>
                  <geom name="link6_collision" fromto="0 0 -0.055 0 -0.01 0.01" size="0.075"/>
                  <body name="link7" pos="0 0.081 0" quat="0 0 1 1">
                    <inertial pos="0 0 0.02" mass="1.2" diaginertia="0.001 0.001 0.001"/>
                    <joint name="joint7" range="-3.05433 3.05433" armature="0.015"/>
                    <geom name="link7_collision" fromto="0 0 0 0 0 0.03" size="0.055"/>
                    <site name="flange" pos="0 0 0.045"/>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="joint1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-320 320"/>
    <motor name="joint2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-320 320"/>
    <motor name="joint3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-176 176"/>
    <motor name="joint4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-176 176"/>
    <motor name="joint5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-110 110"/>
    <motor name="joint6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
    <motor name="joint7" joint="joint7" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
