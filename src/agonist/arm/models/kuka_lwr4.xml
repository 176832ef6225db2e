<!--
  KUKA LWR 4+ - agonist's own MJCF model (no meshes), written by hand for this project.
  The robot of paper 000 (Tiseo et al.): its figure-of-8, line, obstacle and push experiments.

  Sources of every number
  ~~~~~~~~~~~~~~~~~~~~~~~
  [C] CentroEPiaggio/kuka-lwr, lwr_description/model/kuka_lwr.urdf.xacro: the standard LWR 4+
      description that paper 000's public implementation loads (through its
      single_lwr_example/single_lwr_robot package).
      Kinematics: base to A2 (shoulder) 0.11 + 0.2005 = 0.3105 m, A2-A4 (upper arm) 0.4 m,
      A4-A6 (forearm) 0.39 m, A6 axis to flange 0.078 m; joint axes z, -y, z, y, z, -y, z;
      ranges +-170, +-120, +-170, +-120, +-170, +-120, +-170 deg; joint torque limits 176, 176,
      100, 100, 100, 38, 38 N m (the actuator ctrlrange below; the same values appear in the
      LWR 4+ model identified with FloBaRoID, kjyv/FloBaRoID model/kuka_lwr4_identified.urdf).
      [C]'s inertias are placeholders (2 kg cuboids, link 7 a 1 m cube) and are not used.
  [I] kuka-isir/rtt_lwr, lwr_description/urdf/lwr.urdf.xacro (ISIR, A. Hoarau): "URDF with
      inertia matrices for the Kuka LWR 4+", CAD-derived. Same kinematics as [C] (total offsets
      identical); its link frames sit at 0.102, +0.2085, +0.1915, +0.2085, +0.1915, +0.1985,
      +0.078 m along the arm at q = 0 (frames 1, 3, 5 are shifted along their own joint axis
      with respect to [C], which changes nothing kinematically), and this model uses these frames
      so that [I]'s inertial data applies without conversion.
      Used from [I]: all masses and centres of mass; the inertia tensors of link0 and links 2-5.
      Repairs of [I], each stated here:
        link1: [I]'s tensor is ten times that of link3 (the same arm segment, mirrored in y),
               a decimal slip; it is divided by 10.
        link6: [I]'s tensor (0.030 kg m^2 at 1.49 kg, a 0.14 m radius of gyration for a ~0.13 m
               wrist) is implausible; replaced by a solid cylinder of [I]'s mass along the A6
               axis (y), radius 0.06 m, length 0.12 m: Ixx = Izz = m(3r^2+h^2)/12, Iyy = m r^2/2.
        link7: [I]'s tensor (0.042-0.070 kg m^2 at 0.109 kg, a 0.6 m radius of gyration) is
               implausible; replaced by a solid disc of [I]'s mass, radius 0.035 m, thickness
               0.03 m: Ixx = Iyy = m(3r^2+h^2)/12, Izz = m r^2/2.
      Values are rounded to 6 significant digits; products of inertia below 1e-6 kg m^2 and
      centre-of-mass components below 1e-6 m are dropped. Arm mass (links 1-7) 12.4 kg, with
      the base 13.6 kg; KUKA gives about 16 kg for the LWR 4+ with its base.
  [S] paper 002 (Hermus et al.), Table III: its joint damping at damping ratios 0.32-0.42 implies a
      reflected rotor inertia of about 0.01-0.02 kg m^2 at the last joint of a KUKA lightweight arm.

  Armature (reflected rotor inertia) - a documented ESTIMATE, not a measured value
  ~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~~
  Same rule as the iiwa models: 3.75e-4 kg m^2 per N m of torque rating (joint 7 of the
  iiwa 7 anchored at 0.015 kg m^2 for 40 N m [S]), giving 0.066, 0.066, 0.0375, 0.0375,
  0.0375, 0.01425, 0.01425 kg m^2.

  Other modelling choices
  - damping 0 and no friction on every joint: the controllers add damping.
  - Frame names (Pinocchio's buildModelFromMJCF creates frames of the same names): bodies link0,
    link1..link7 (BODY frames; paper 000's "link 4" elbow and "link 7" end-effector),
    joints joint1..joint7 (JOINT frames), sites "elbow" (origin of link4, on the A4 axis) and
    "flange" (origin of link7 = tool flange, 0.078 m beyond A6) become OP_FRAMEs.
  - Integrator implicitfast at 0.25 ms: as cheap as Euler, and stable for any joint damping or
    velocity-dependent actuator the simulation layer may add; the controller's damping is
    computed outside MuJoCo from sampled velocities and held for a control period, so this does
    not smooth the sampled-data behaviour.

  Contact setup
  - All arm settings live in the default class "arm" (childclass of the base), so geoms,
    joints and sites that the simulation layer adds keep MuJoCo's defaults.
  - Every link collision geom has contype="1" conaffinity="0": arm geoms never collide with each
    other (1 & 0 = 0 both ways), so adjacent links (whose capsules overlap at the joints) and the
    rest of the arm do not self-collide. An external geom (the figure-of-8's obstacle box) collides
    with the arm when its conaffinity has bit 0 set, e.g. MuJoCo's default contype="1"
    conaffinity="1".
  - Capsules of radius 0.06-0.07 m approximate the LWR's cylindrical segments, offset towards
    each segment's centre of mass; link6 is the wrist housing along A6, link7 the flange disc.
-->
<mujoco model="kuka_lwr4">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.00025" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint type="hinge" limited="true" damping="0" frictionloss="0"/>
      <geom type="capsule" contype="1" conaffinity="0" group="3" rgba="1 0.49 0 0.5"/>
      <site size="0.005" group="4" rgba="1 0 0 1"/>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="arm">
      <inertial pos="-0.000638499 0 0.048229" mass="1.21032"
                fullinertia="0.0262561 0.0280725 0.0306998 0 0 0"/>
      <geom name="link0_collision" type="cylinder" pos="0 0 0.051" size="0.07 0.051"/>
      <body name="link1" pos="0 0 0.102">
        <inertial pos="0 0.0233273 0.118146" mass="2.30340"
                  fullinertia="0.0156081 0.0153468 0.00440736 0 0 0.00319169"/>
        <joint name="joint1" axis="0 0 1" range="-2.9670597 2.9670597" armature="0.066"/>
        <geom name="link1_collision" fromto="0 0.02 0.03 0 0.02 0.19" size="0.07"/>
        <body name="link2" pos="0 0 0.2085">
          <inertial pos="0 -0.0327465 0.0736557" mass="2.30344"
                    fullinertia="0.0142349 0.0141320 0.00424792 0 0 0.00228090"/>
          <joint name="joint2" axis="0 -1 0" range="-2.0943951 2.0943951" armature="0.066"/>
          <geom name="link2_collision" fromto="0 -0.02 0 0 -0.02 0.17" size="0.07"/>
          <body name="link3" pos="0 0 0.1915">
            <inertial pos="0 -0.0233298 0.118150" mass="2.30342"
                      fullinertia="0.0156098 0.0153477 0.00440714 0 0 -0.00319216"/>
            <joint name="joint3" axis="0 0 1" range="-2.9670597 2.9670597" armature="0.0375"/>
            <geom name="link3_collision" fromto="0 -0.02 0.03 0 -0.02 0.19" size="0.07"/>
            <body name="link4" pos="0 0 0.2085">
              <inertial pos="0 0.0327442 0.0736588" mass="2.30344"
                        fullinertia="0.0142337 0.0141316 0.00424817 0 0 -0.00228056"/>
              <joint name="joint4" axis="0 1 0" range="-2.0943951 2.0943951" armature="0.0375"/>
              <site name="elbow" pos="0 0 0"/>
              <geom name="link4_collision" fromto="0 0.02 0 0 0.02 0.17" size="0.07"/>
              <body name="link5" pos="0 0 0.1915">
                <inertial pos="0 0.0207752 0.0862054" mass="1.60060"
                          fullinertia="0.00880807 0.00813520 0.00359712 0 0 0.00261444"/>
                <joint name="joint5" axis="0 0 1" range="-2.9670597 2.9670597" armature="0.0375"/>
                <geom name="link5_collision" fromto="0 0.015 0.02 0 0.015 0.17" size="0.065"/>
                <body name="link6" pos="0 0 0.1985">
                  <inertial pos="0 -0.00451754 -0.00295325" mass="1.49302"
                            fullinertia="0.00313534 0.00268744 0.00313534 0 0 0"/>
                  <joint name="joint6" axis="0 -1 0" range="-2.0943951 2.0943951" armature="0.01425"/>
                  <geom name="link6_collision" fromto="0 -0.03 0 0 0.03 0" size="0.065"/>
                  <body name="link7" pos="0 0 0.078">
                    <inertial pos="0 0 -0.0158147" mass="0.108688"
                              fullinertia="4.14373e-05 4.14373e-05 6.65714e-05 0 0 0"/>
                    <joint name="joint7" axis="0 0 1" range="-2.9670597 2.9670597" armature="0.01425"/>
                    <geom name="link7_collision" fromto="0 0 -0.025 0 0 -0.005" size="0.04"/>
                    <site name="flange" pos="0 0 0"/>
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
    <motor name="joint3" joint="joint3" gear="1" ctrllimited="true" ctrlrange="-100 100"/>
    <motor name="joint4" joint="joint4" gear="1" ctrllimited="true" ctrlrange="-100 100"/>
    <motor name="joint5" joint="joint5" gear="1" ctrllimited="true" ctrlrange="-100 100"/>
    <motor name="joint6" joint="joint6" gear="1" ctrllimited="true" ctrlrange="-38 38"/>
    <motor name="joint7" joint="joint7" gear="1" ctrllimited="true" ctrlrange="-38 38"/>
  </actuator>
</mujoco>
