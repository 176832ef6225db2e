"""Property tests of the packaged MJCF models (``agonist.arm.models``).

Every model must load in MuJoCo and in Pinocchio, describe a physically valid 7-joint arm with
torque actuators at the documented limits, and give the same kinematics and mass matrix in both
libraries. The iiwa 14 model is also cross-checked against MuJoCo Menagerie's MJCF when the
shared reference folder is present (it is not shipped with the package).
"""

from itertools import permutations
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from agonist.arm import models

# Documented joint torque limits in N m (KUKA data sheets, cited in each model's header).
TORQUE_LIMITS = {
    "kuka_lwr4": [176, 176, 100, 100, 100, 38, 38],
    "kuka_iiwa7": [176, 176, 110, 110, 110, 40, 40],
    "kuka_iiwa14": [320, 320, 176, 176, 110, 40, 40],
}
# Documented heights (m) of the elbow (A4 axis) and of the tool flange above the base at q = 0
# (arm straight up): sums of the published link offsets cited in each model's header.
STRAIGHT_UP_HEIGHTS = {
    "kuka_lwr4": (0.3105 + 0.4, 0.3105 + 0.4 + 0.39 + 0.078),
    "kuka_iiwa7": (0.34 + 0.4, 0.34 + 0.4 + 0.4 + 0.126),
    "kuka_iiwa14": (0.36 + 0.42, 0.36 + 0.42 + 0.4 + 0.126),
}
JOINTS = [f"joint{i}" for i in range(1, 8)]
LINKS = [f"link{i}" for i in range(1, 8)]
SITES = ["elbow", "flange"]
N_SAMPLES = 50

REFERENCE_DIR = Path(__file__).resolve().parents[2] / "shared" / "reference-models"
REFERENCE_IIWA14 = REFERENCE_DIR / "kuka_iiwa_14" / "iiwa14.xml"


# ----------------------------------------------------------------------------- helpers


def load_mujoco(name):
    return mujoco.MjModel.from_xml_path(models.path(name))


def load_pinocchio(name):
    return pin.buildModelFromMJCF(models.path(name))


def random_configurations(mj_model, n=N_SAMPLES, seed=0):
    """``n`` configurations drawn uniformly within the joint limits of ``mj_model``."""
    rng = np.random.default_rng(seed)
    low, high = mj_model.jnt_range[:, 0], mj_model.jnt_range[:, 1]
    return rng.uniform(low, high, size=(n, mj_model.nq))


def mj_id(mj_model, kind, name):
    index = mujoco.mj_name2id(mj_model, kind, name)
    assert index >= 0, f"no {kind.name} named {name!r}"
    return index


def body_inertia_in_body_frame(mj_model, body):
    """(mass, com in the body frame, 3x3 inertia about the com in body axes) of a MuJoCo body."""
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, mj_model.body_iquat[body])
    rotation = rotation.reshape(3, 3)
    tensor = rotation @ np.diag(mj_model.body_inertia[body]) @ rotation.T
    return mj_model.body_mass[body], mj_model.body_ipos[body].copy(), tensor


def assert_physical_inertia(mass, tensor, label):
    assert mass > 0, f"{label}: mass {mass} is not positive"
    np.testing.assert_allclose(tensor, tensor.T, atol=1e-15, err_msg=f"{label}: not symmetric")
    principal = np.linalg.eigvalsh(tensor)
    assert np.all(principal > 0), f"{label}: inertia not positive definite, {principal}"
    for a, b, c in permutations(principal):
        assert a + b >= c * (1 - 1e-12), f"{label}: triangle inequality fails, {principal}"


def load_reference_iiwa14():
    """Menagerie's iiwa 14 MJCF compiled by MuJoCo without its (unshipped) mesh geoms."""
    spec = mujoco.MjSpec.from_file(str(REFERENCE_IIWA14))
    for geom in list(spec.geoms):
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)
    return spec.compile()


needs_reference = pytest.mark.skipif(
    not REFERENCE_IIWA14.is_file(),
    reason=f"reference model {REFERENCE_IIWA14} not present (shared reference-models folder "
    "is only available in the project workspace)",
)


# ----------------------------------------------------------------------------- accessor


def test_names_lists_the_three_arms():
    assert sorted(models.names()) == sorted(TORQUE_LIMITS)


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_path_is_an_absolute_packaged_file(name):
    path = Path(models.path(name))
    assert path.is_absolute()
    assert path.is_file()
    assert path.suffix == ".xml"
    assert path.parent == Path(models.__file__).resolve().parent


def test_unknown_name_raises_value_error_listing_the_names():
    with pytest.raises(ValueError) as error:
        models.path("nope")
    message = str(error.value)
    assert "nope" in message
    for name in models.names():
        assert name in message


# ----------------------------------------------------------------------------- MuJoCo


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_mujoco_joints_actuators_and_sites(name):
    m = load_mujoco(name)
    assert m.nq == m.nv == m.njnt == 7
    assert m.nmesh == 0, "models ship without meshes"
    assert m.opt.timestep == pytest.approx(0.00025)
    for j, joint in enumerate(JOINTS):
        assert mj_id(m, mujoco.mjtObj.mjOBJ_JOINT, joint) == j
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        assert m.jnt_limited[j]
        low, high = m.jnt_range[j]
        assert low < 0 < high
        assert m.dof_damping[j] == 0
        assert m.dof_frictionloss[j] == 0
        assert m.dof_armature[j] > 0
    # the joint chain is link1 -> ... -> link7
    for j, link in enumerate(LINKS):
        body = mj_id(m, mujoco.mjtObj.mjOBJ_BODY, link)
        assert m.jnt_bodyid[j] == body
        if j > 0:
            assert m.body_parentid[body] == mj_id(m, mujoco.mjtObj.mjOBJ_BODY, LINKS[j - 1])

    assert m.nu == 7
    limits = np.array(TORQUE_LIMITS[name], dtype=float)
    for a, joint in enumerate(JOINTS):
        assert mj_id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, joint) == a
        assert m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        assert m.actuator_trnid[a, 0] == mj_id(m, mujoco.mjtObj.mjOBJ_JOINT, joint)
        assert m.actuator_gear[a, 0] == 1
        assert m.actuator_ctrllimited[a]
        assert m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE  # a pure torque source
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 0], -limits)
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 1], limits)

    elbow = mj_id(m, mujoco.mjtObj.mjOBJ_SITE, "elbow")
    assert m.site_bodyid[elbow] == mj_id(m, mujoco.mjtObj.mjOBJ_BODY, "link4")
    np.testing.assert_array_equal(m.site_pos[elbow], 0.0)
    flange = mj_id(m, mujoco.mjtObj.mjOBJ_SITE, "flange")
    assert m.site_bodyid[flange] == mj_id(m, mujoco.mjtObj.mjOBJ_BODY, "link7")


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_straight_up_elbow_and_flange_heights_match_the_data_sheet(name):
    m = load_mujoco(name)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)  # qpos = 0
    for site, height in zip(SITES, STRAIGHT_UP_HEIGHTS[name]):
        np.testing.assert_allclose(d.site(site).xpos, [0.0, 0.0, height], atol=1e-12)


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_mujoco_link_inertias_are_physical(name):
    m = load_mujoco(name)
    for body in range(1, m.nbody):
        mass, _, tensor = body_inertia_in_body_frame(m, body)
        assert_physical_inertia(mass, tensor, f"{name} body {m.body(body).name}")


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_arm_does_not_self_collide_but_touches_external_geoms(name):
    m = load_mujoco(name)
    arm_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    assert arm_geoms, "the arm has collision geometry"
    for g in arm_geoms:
        assert m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH
    for a in arm_geoms:
        for b in arm_geoms:
            compatible = (m.geom_contype[a] & m.geom_conaffinity[b]) or (
                m.geom_contype[b] & m.geom_conaffinity[a]
            )
            assert not compatible, f"geoms {m.geom(a).name} and {m.geom(b).name} can collide"

    # A default world box (contype = conaffinity = 1) placed at the elbow touches the arm.
    spec = mujoco.MjSpec.from_file(models.path(name))
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    elbow = data.site("elbow").xpos.copy()
    box = spec.worldbody.add_geom()
    box.name = "obstacle"
    box.type = mujoco.mjtGeom.mjGEOM_BOX
    box.size = [0.05, 0.05, 0.05]
    box.pos = elbow
    world = spec.compile()
    world_data = mujoco.MjData(world)
    mujoco.mj_forward(world, world_data)
    obstacle = mj_id(world, mujoco.mjtObj.mjOBJ_GEOM, "obstacle")
    touching = {
        world.geom_bodyid[c.geom[1] if c.geom[0] == obstacle else c.geom[0]]
        for c in world_data.contact[: world_data.ncon]
        if obstacle in (c.geom[0], c.geom[1])
    }
    assert mj_id(world, mujoco.mjtObj.mjOBJ_BODY, "link4") in touching or mj_id(
        world, mujoco.mjtObj.mjOBJ_BODY, "link3"
    ) in touching
    for c in world_data.contact[: world_data.ncon]:
        assert obstacle in (c.geom[0], c.geom[1]), "only contacts with the obstacle exist"


# ----------------------------------------------------------------------------- Pinocchio


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_pinocchio_loads_with_named_frames(name):
    m = load_mujoco(name)
    model = load_pinocchio(name)
    assert model.nq == model.nv == 7
    assert [model.names[j] for j in range(1, model.njoints)] == JOINTS
    for link in LINKS:
        assert model.existFrame(link)
        assert model.frames[model.getFrameId(link)].type == pin.FrameType.BODY
    for site in SITES:
        assert model.existFrame(site)
        assert model.frames[model.getFrameId(site)].type == pin.FrameType.OP_FRAME
    # buildModelFromMJCF reads the MJCF joint armature and ranges
    np.testing.assert_allclose(model.armature, m.dof_armature, rtol=0, atol=1e-15)
    np.testing.assert_allclose(model.lowerPositionLimit, m.jnt_range[:, 0], atol=1e-15)
    np.testing.assert_allclose(model.upperPositionLimit, m.jnt_range[:, 1], atol=1e-15)
    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        assert_physical_inertia(inertia.mass, inertia.inertia, f"{name} {model.names[j]}")


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_mujoco_and_pinocchio_agree_on_frames(name):
    m = load_mujoco(name)
    d = mujoco.MjData(m)
    model = load_pinocchio(name)
    data = model.createData()
    for q in random_configurations(m):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        pin.framesForwardKinematics(model, data, q)
        for site in SITES:
            placement = data.oMf[model.getFrameId(site)]
            np.testing.assert_allclose(placement.translation, d.site(site).xpos, atol=1e-9)
            np.testing.assert_allclose(
                placement.rotation, d.site(site).xmat.reshape(3, 3), atol=1e-9
            )
        for link in LINKS:
            placement = data.oMf[model.getFrameId(link)]
            np.testing.assert_allclose(placement.translation, d.body(link).xpos, atol=1e-9)
            np.testing.assert_allclose(
                placement.rotation, d.body(link).xmat.reshape(3, 3), atol=1e-9
            )


@pytest.mark.parametrize("name", sorted(TORQUE_LIMITS))
def test_mujoco_and_pinocchio_agree_on_mass_matrix_and_gravity(name):
    m = load_mujoco(name)
    d = mujoco.MjData(m)
    model = load_pinocchio(name)
    data = model.createData()
    mass_matrix = np.zeros((m.nv, m.nv))
    for q in random_configurations(m, seed=1):
        d.qpos[:] = q
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, mass_matrix)  # includes the armature
        upper = pin.crba(model, data, q)  # includes model.armature; fills the upper triangle
        crba = np.triu(upper) + np.triu(upper, 1).T
        np.testing.assert_allclose(crba, mass_matrix, atol=1e-8)
        # at rest, MuJoCo's bias force is the gravity torque
        gravity = pin.computeGeneralizedGravity(model, data, q)
        np.testing.assert_allclose(gravity, d.qfrc_bias, atol=1e-8)


# ----------------------------------------------------------------------------- iiwa 14 reference


@needs_reference
def test_iiwa14_kinematics_match_reference():
    ours, ref = load_mujoco("kuka_iiwa14"), load_reference_iiwa14()
    for joint in JOINTS:
        a, b = ours.joint(joint), ref.joint(joint)
        np.testing.assert_allclose(a.range, b.range, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.axis, b.axis, rtol=0, atol=1e-12)
    d_ours, d_ref = mujoco.MjData(ours), mujoco.MjData(ref)
    bodies = ["base"] + LINKS
    for q in random_configurations(ours, seed=2):
        d_ours.qpos[:] = q
        d_ref.qpos[:] = q
        mujoco.mj_kinematics(ours, d_ours)
        mujoco.mj_kinematics(ref, d_ref)
        for body in bodies:
            np.testing.assert_allclose(d_ours.body(body).xpos, d_ref.body(body).xpos, atol=1e-9)
            np.testing.assert_allclose(d_ours.body(body).xmat, d_ref.body(body).xmat, atol=1e-9)
        # the flange is the reference's attachment site
        np.testing.assert_allclose(
            d_ours.site("flange").xpos, d_ref.site("attachment_site").xpos, atol=1e-9
        )


@needs_reference
def test_iiwa14_masses_and_inertias_match_reference():
    ours, ref = load_mujoco("kuka_iiwa14"), load_reference_iiwa14()
    for body in ["base"] + LINKS:
        mass, com, tensor = body_inertia_in_body_frame(ours, ours.body(body).id)
        ref_mass, ref_com, ref_tensor = body_inertia_in_body_frame(ref, ref.body(body).id)
        assert mass == pytest.approx(ref_mass, rel=1e-12)
        np.testing.assert_allclose(com, ref_com, rtol=0, atol=1e-12)
        np.testing.assert_allclose(tensor, ref_tensor, rtol=0, atol=1e-12)


@needs_reference
def test_iiwa14_pinocchio_inertias_match_reference():
    ours = load_pinocchio("kuka_iiwa14")
    ref = pin.buildModelFromMJCF(str(REFERENCE_IIWA14))
    assert [ref.names[j] for j in range(1, ref.njoints)] == JOINTS
    for j in range(1, ours.njoints):
        a, b = ours.inertias[j], ref.inertias[j]
        assert a.mass == pytest.approx(b.mass, rel=1e-12)
        np.testing.assert_allclose(a.lever, b.lever, atol=1e-12)
        np.testing.assert_allclose(a.inertia, b.inertia, atol=1e-12)
        np.testing.assert_allclose(
            ours.jointPlacements[j].homogeneous, ref.jointPlacements[j].homogeneous, atol=1e-12
        )
