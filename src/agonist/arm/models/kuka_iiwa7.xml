<!--
  KUKA LBR iiwa 7 R800 - agonist's own MJCF model (no meshes), written by hand for this project.
  The robot of paper 002 (Hermus et al.): its crank-turning study.

  Sources of every number
  ~~~~~~~~~~~~~~~~~~~~~~~
  [K] KUKA, LBR iiwa 7 R800 technical data / "LBR iiwa" brochure: A2 axis 340 mm above the base
      flange, A2-A4 400 mm, A4-A6 400 mm, A6 axis to tool flange 126 mm; joint ranges +-170,
      +-120, +-170, +-120, +-170, +-120, +-175 deg; maximum joint torques A1..A7 = 176, 176, 110,
      110, 110, 40, 40 N m (the actuator ctrlrange below).
  [D] Drake, manipulation/models/iiwa_description/iiwa7/iiwa7_no_collision.sdf
      (RobotLocomotion/drake, BSD-3-Clause): every link mass, centre of mass and diagonal inertia
      (base link0 included), the joint axes, and the positions of the link frames that do not sit
      on a joint axis given by [K] (link1 at 157.5 mm, link3 184.5 mm above A2, link5 184 mm above
      A4, link7 80 mm beyond A6). Drake's link frames have the same orientations as the
      Drake/Menagerie iiwa 14 frames used in kuka_iiwa14.xml (checked by composing the
      rotations), so the inertial data of [D] is used in its own frames without conversion.
      Drake places A2 and A6 at 340.5 mm and 1139.5 mm; this model follows the datasheet [K]
      (340 mm and 1140 mm), a 0.5 mm difference.
  [S] paper 002 (Hermus et al.), Table III: its joint damping with damping ratios 0.32-0.42 implies
      about 0.01-0.02 kg m^2 at joint 7.

  Armature (reflected rotor inertia) - a documented ESTIMATE, not a measured value
  ~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~
  KUKA publishes no rotor inertias. Joint 7 is anchored at 0.015 kg m^2 (middle of [S]); the
  other joints scale with their torque rating [K] (a frameless torque motor's rotor inertia grows
  roughly with its torque, the gear ratio is similar on all axes): 3.75e-4 kg m^2 per N m, giving
  0.066, 0.066, 0.04125, 0.04125, 0.04125, 0.015, 0.015 kg m^2. Without it, joint 7 (link inertia
  a few 1e-3 kg m^2) is unstable under Table III damping at a 200 Hz zero-order hold [S].

  Other modelling choices
  - damping 0 and no friction on every joint: the controllers add damping.
  - Frame names (Pinocchio's buildModelFromMJCF creates frames of the same names): bodies base,
    link1..link7 (BODY frames), joints joint1..joint7 (JOINT frames), sites "elbow" (origin of
    link4, on the A4 axis) and "flange" (tool flange, 46 mm beyond the link7 origin, i.e. 126 mm
    beyond A6 [K]) become OP_FRAMEs.
  - Integrator implicitfast at 0.25 ms: as cheap as Euler, and stable for any joint damping or
    velocity-dependent actuator the simulation layer may add; the controller's damping is
    computed outside MuJoCo from sampled velocities and held for a control period, so this does
    not smooth the sampled-data behaviour.

  Contact setup
  - All arm settings live in the default class "arm" (childclass of the base), so geoms,
    joints and sites that the simulation layer adds keep MuJoCo's defaults.
  - Every link collision geom has contype="1" conaffinity="0": arm geoms never collide with each
    other (1 & 0 = 0 both ways), so adjacent links (whose capsules overlap at the joints) and the
    rest of the arm do not self-collide. An external geom collides with the arm when its
    conaffinity has bit 0 set, e.g. MuJoCo's default contype="1" conaffinity="1".
  - Capsules are coarse hulls of the real links (radius 5-8 cm); the base is static.
-->
<mujoco model="kuka_iiwa7">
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
      <inertial pos="-0.013 0 0.07" mass="3.863" diaginertia="0.0141 0.0171 0.0178"/>
      <geom name="base_collision" fromto="0 0 0.03 0 0 0.12" size="0.1"/>
      <body name="link1" pos="0 0 0.1575">
        <inertial pos="0 -0.0347 0.113" mass="2.7025" diaginertia="0.0171 0.0163 0.006"/>
        <joint name="joint1" range="-2.96706 2.96706" armature="0.066"/>
        <geom name="link1_collision" fromto="0 0 0 0 -0.035 0.115" size="0.075"/>
        <body name="link2" pos="0 0 0.1825" quat="0 0 1 1">
          <inertial pos="0 0.0668 0.0344" mass="2.7258" diaginertia="0.017 0.0162 0.0061"/>
          <joint name="joint2" range="-2.0944 2.0944" armature="0.066"/>
          <geom name="link2_collision" fromto="0 0 0.02 0 0.155 0.01" size="0.075"/>
          <body name="link3" pos="0 0.1845 0" quat="0 0 1 1">
            <inertial pos="0 0.0296 0.1265" mass="3.175" diaginertia="0.025 0.0238 0.0076"/>
            <joint name="joint3" range="-2.96706 2.96706" armature="0.04125"/>
            <geom name="link3_collision" fromto="0 0.01 0.04 0 0.035 0.2" size="0.07"/>
            <body name="link4" pos="0 0 0.2155" quat="1 1 0 0">
              <inertial pos="0 0.067 0.034" mass="2.73" diaginertia="0.017 0.0162 0.0061"/>
              <joint name="joint4" range="-2.0944 2.0944" armature="0.04125"/>
              <site name="elbow" pos="0 0 0"/>
              <geom name="link4_collision" fromto="0 0.01 0.04 0 0.155 0.01" size="0.07"/>
              <body name="link5" pos="0 0.184 0" quat="0 0 1 1">
                <inertial pos="0.0001 0.021 0.076" mass="1.69" diaginertia="0.01 0.0087 0.00449"/>
                <joint name="joint5" range="-2.96706 2.96706" armature="0.04125"/>
                <geom name="link5_collision" fromto="0 0.01 0.035 0 0.06 0.18" size="0.06"/>
                <body name="link6" pos="0 0 0.216" quat="1 1 0 0">
                  <inertial pos="0 0.0026 0.0005" mass="1.8" diaginertia="0.0051 0.0049 0.0035"/>
                  <joint name="joint6" range="-2.0944 2.0944" armature="0.015"/>
                  <geom name="link6_collision" fromto="0 0 -0.055 0 -0.01 0.01" size="0.07"/>
                  <body name="link7" pos="0 0.08 0" quat="0 0 1 1">
                    <inertial pos="0 0 0.0294" mass="0.4" diaginertia="0.0004 0.0004 0.0005"/>
                    <joint name="joint7" range="-3.05433 3.05433" armature="0.015"/>
                    <geom name="link7_collision" fromto="0 0 0 0 0 0.03" size="0.05"/>
                    <site name="flange" pos="0 0 0.046"/>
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
    <motor name="joint1" joint="joint1" gear="1" ctrllimited="true" ctrlrange="-176 176"/>
    <motor name="joint2" joint="joint2" gear="1" ctrllimited="true" ctrlrange="-176 176"/>
    <motor name="joint3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-110 110"/>
    <motor name="joint4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-110 110"/>
    <motor name="joint5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-110 110"/>
    <motor name="joint6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
    <motor name="joint7" joint="joint7" gear="1" ctrllimited="true" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
