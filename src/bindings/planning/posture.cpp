// agonist._core: the bindings of include/agonist/planning/posture.hpp (the postural optimisation's
// inner loop; src/agonist/planning/posture.py is its Python face).
#include <vector>

#include "agonist/planning/posture.hpp"
#include "common.hpp"

namespace agonist::bindings {

namespace {

using RowMajorRef = Eigen::Ref<const RowMajorMatrix>;

/// (e, A, |e_p| [m], |e_r| [rad]) as Python sees a residual.
nb::tuple residual_tuple(const PoseResidual& residual) {
  return nb::make_tuple(VectorX(residual.error), MatrixX(residual.jacobian), residual.position_error,
                        residual.orientation_error);
}

void require_configuration(const PostureSolver& solver, const char* owner, const VectorRef& q) {
  require_size(owner, "q", solver.nv(), q.size());
  detail::require_finite_entries(owner, "q", q);
}

PostureSolver make_solver(const RobotModel& model, Eigen::Index frame, const VectorRef& lower, const VectorRef& upper,
                          const VectorRef& posture_weights, const Vector3d& offset, bool orientation,
                          double pose_weight, double limit_weight, double regularisation, double max_step,
                          double limit_band, double position_precision, double orientation_precision,
                          double position_tolerance, double orientation_tolerance) {
  PostureSettings settings;
  settings.frame = frame;
  settings.offset = offset;
  settings.orientation = orientation;
  settings.pose_weight = pose_weight;
  settings.limit_weight = limit_weight;
  settings.posture_weights = posture_weights;
  settings.regularisation = regularisation;
  settings.max_step = max_step;
  settings.limit_band = limit_band;
  settings.lower = lower;
  settings.upper = upper;
  settings.position_precision = position_precision;
  settings.orientation_precision = orientation_precision;
  settings.position_tolerance = position_tolerance;
  settings.orientation_tolerance = orientation_tolerance;
  return PostureSolver(model, std::move(settings));
}

}  // namespace

void bind_posture(nb::module_& m) {
  m.def("rotation_log_jacobian", &rotation_log_jacobian, "log"_a,
        "Jlog(r), the inverse right Jacobian of SO(3) at a rotation vector r [rad]:\n"
        "log(R exp([d]x)) = r + Jlog(r) d + O(|d|^2).");

  nb::class_<PostureSolver>(m, "PostureSolver",
                            "The postural optimisation's damped Gauss-Newton iterations on a copy of a RobotModel\n"
                            "(agonist.planning.PosturalOptimizer is its Python face and documents the method).\n"
                            "Residuals are tuples (e, A, |e_p| [m], |e_r| [rad]), e = [p_d - p; log(R_d R^T)] and\n"
                            "A = -de/dq = [J_v; Jlog J_w].")
      .def("__init__", [](PostureSolver* self, const RobotModel& model, Eigen::Index frame, const VectorRef& lower,
                          const VectorRef& upper, const VectorRef& posture_weights, const Vector3d& offset,
                          bool orientation, double pose_weight, double limit_weight, double regularisation,
                          double max_step, double limit_band, double position_precision,
                          double orientation_precision, double position_tolerance, double orientation_tolerance) {
             new (self) PostureSolver(make_solver(model, frame, lower, upper, posture_weights, offset, orientation,
                                                  pose_weight, limit_weight, regularisation, max_step, limit_band,
                                                  position_precision, orientation_precision, position_tolerance,
                                                  orientation_tolerance));
           }, "model"_a, "frame"_a, "lower"_a, "upper"_a, "posture_weights"_a, nb::kw_only(),
           "offset"_a = Vector3d::Zero(), "orientation"_a = true, "pose_weight"_a = 1e3, "limit_weight"_a = 2e3,
           "regularisation"_a = 1e-3, "max_step"_a = 0.1, "limit_band"_a = 0.05, "position_precision"_a = 1e-5,
           "orientation_precision"_a = 1e-5, "position_tolerance"_a = 1e-3,
           "orientation_tolerance"_a = 0.017453292519943295,
           "lower, upper: the hard bounds [rad]; posture_weights: W [1/rad^2]; the rest as\n"
           "PosturalOptimizer's arguments of the same names.")
      .def_prop_ro("nv", &PostureSolver::nv)
      .def_prop_ro("rows", &PostureSolver::rows, "The rows of e and A: 6 with orientation, 3 without.")
      .def_prop_ro("residual", [](const PostureSolver& solver) { return residual_tuple(solver.residual()); },
                   "The residual of the last evaluation.")
      .def_prop_ro("converged", &PostureSolver::converged, "The last residual is within the precisions.")
      .def_prop_ro("accepted", &PostureSolver::accepted, "The last residual is within the tolerances.")
      .def("evaluate", [](PostureSolver& solver, const VectorRef& q, const Vector3d& position, const Matrix3d& rotation) {
             require_configuration(solver, "PostureSolver.evaluate", q);
             return residual_tuple(solver.evaluate(q, position, rotation));
           }, "q"_a, "position"_a, "rotation"_a, "The residual at q [rad] for the target position [m] and rotation.")
      .def("step", [](PostureSolver& solver, const VectorRef& q, const Vector3d& position, const Matrix3d& rotation,
                      const VectorRef& nominal, double pull) {
             require_configuration(solver, "PostureSolver.step", q);
             require_size("PostureSolver.step", "nominal", solver.nv(), nominal.size());
             VectorX q_next(solver.nv());
             solver.step(q, solver.evaluate(q, position, rotation), nominal, pull, q_next);
             return q_next;
           }, "q"_a, "position"_a, "rotation"_a, "nominal"_a, "pull"_a,
           "q [rad] after one damped Gauss-Newton step from q with the pull to the nominal posture.")
      .def("converge", [](PostureSolver& solver, const VectorRef& q, const Vector3d& position, const Matrix3d& rotation,
                          const VectorRef& nominal, Eigen::Index budget, double pull, Eigen::Index pulled_iterations) {
             require_configuration(solver, "PostureSolver.converge", q);
             require_size("PostureSolver.converge", "nominal", solver.nv(), nominal.size());
             VectorX solution = q;
             const Eigen::Index iterations =
                 solver.converge(solution, position, rotation, nominal, budget, pull, pulled_iterations);
             return nb::make_tuple(solution, iterations);
           }, "q"_a, "position"_a, "rotation"_a, "nominal"_a, "budget"_a, "pull"_a, "pulled_iterations"_a,
           "(q [rad], iterations): iterates from q until the residual is within the precisions or\n"
           "the budget is spent; the first pulled_iterations pull by `pull`. See residual.")
      .def("track", [](PostureSolver& solver, const VectorRef& q, const RowMajorRef& positions, const Matrix3d& rotation,
                       const VectorRef& nominal, const VectorRef& pulls, Eigen::Index budget) {
             require_configuration(solver, "PostureSolver.track", q);
             VectorX solution = q;
             RowMajorMatrix joint_positions(positions.rows(), solver.nv());
             RowMajorMatrix jacobians(positions.rows(), solver.rows() * solver.nv());
             const Eigen::Index done =
                 solver.track(solution, positions, rotation, nominal, pulls, budget, joint_positions, jacobians);
             return nb::make_tuple(RowMajorMatrix(joint_positions.topRows(done)),
                                   RowMajorMatrix(jacobians.topRows(done)));
           }, "q"_a, "positions"_a, "rotation"_a, "nominal"_a, "pulls"_a, "budget"_a,
           "(q_ref (done x nv) [rad], A (done x rows * nv, each row-major)) along the targets\n"
           "`positions` (samples x 3) [m], warm-started from q; stops after the first sample whose\n"
           "residual is not accepted (see residual).");

  m.def("frame_references", [](RobotModel& model, const std::vector<Eigen::Index>& frames,
                               const std::vector<Vector3d>& offsets, const RowMajorRef& q, const RowMajorRef& dq) {
          nb::list references;
          for (const FrameReference& reference : frame_references(model, frames, offsets, q, dq))
            references.append(nb::make_tuple(reference.positions, reference.rotations, reference.velocities));
          return references;
        }, "model"_a, "frames"_a, "offsets"_a, "q"_a, "dq"_a,
        "[(positions (N x 3) [m], rotations (N x 9, row-major), velocities J dq (N x 6) [m/s; rad/s])]\n"
        "of each frame's point at its offset [m] along q, dq (N x nv); updates the model.");
}

}  // namespace agonist::bindings
