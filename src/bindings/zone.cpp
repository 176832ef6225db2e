// agonist._core: the bindings of include/agonist/zone.hpp: zones and the target projection.
#include "agonist/zone.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_zone(nb::module_& m) {
  nb::enum_<ZoneShape>(m, "ZoneShape", "A zone's shape.")
      .value("box", ZoneShape::box)
      .value("sphere", ZoneShape::sphere)
      .value("cylinder", ZoneShape::cylinder);

  nb::class_<Zone>(m, "Zone",
                   "A zone in the world: shape, centre [m], rotation (zone axes in world coordinates), size [m]\n"
                   "(a box's half-extents; a sphere's radius in size[0]; a cylinder's radius and half-length along\n"
                   "its z in size[0], size[1]), keep_in (else keep-out) and a name.")
      .def("__init__", [](Zone* self, ZoneShape shape, const Eigen::Vector3d& centre, const Eigen::Matrix3d& rotation,
                          const Eigen::Vector3d& size, bool keep_in, std::string name) {
             new (self) Zone{shape, centre, rotation, size, keep_in, std::move(name)};
           }, "shape"_a, "centre"_a, "rotation"_a, "size"_a, "keep_in"_a = false, "name"_a = "zone")
      .def_ro("shape", &Zone::shape)
      .def_prop_ro("centre", [](const Zone& z) { return Eigen::Vector3d(z.centre); }, "[m].")
      .def_prop_ro("rotation", [](const Zone& z) { return Eigen::Matrix3d(z.rotation); })
      .def_prop_ro("size", [](const Zone& z) { return Eigen::Vector3d(z.size); }, "[m].")
      .def_ro("keep_in", &Zone::keep_in)
      .def_ro("name", &Zone::name)
      .def("signed_distance", [](const Zone& z, const Eigen::Vector3d& point) {
             Eigen::Vector3d gradient;
             const double distance = z.signed_distance(point, gradient);
             return nb::make_tuple(distance, gradient);
           }, "point"_a, "(signed distance [m] of a world point to the surface, negative inside; its gradient).");

  nb::class_<TargetProjection>(m, "TargetProjection",
                               "A target moved out of keep-out zones and into keep-in ones by a margin, a face held with\n"
                               "hysteresis (docs/theory.md, \"Zones\").")
      .def(nb::init<std::vector<Zone>, double, double, double>(), "zones"_a, "margin"_a, "hysteresis"_a,
           "blend"_a = 0.0,
           "margin m [m] > 0, hysteresis [m] >= 0, blend w [m] in [0, m]: a target within w of the margin is\n"
           "moved onto a curve that meets it with a continuous velocity (0: the hard projection).")
      .def("project", [](TargetProjection& p, const Eigen::Vector3d& target, const Eigen::Vector3d& velocity) {
             Eigen::Vector3d projected_velocity = velocity;
             const Eigen::Vector3d projected = p.project(target, projected_velocity);
             return nb::make_tuple(projected, projected_velocity);
           }, "target"_a, "velocity"_a, "(the projected target [m], its velocity [m/s]).")
      .def_prop_ro("active", &TargetProjection::active, "Whether the last project() moved the target.")
      .def_prop_ro("margin", &TargetProjection::margin, "[m].")
      .def_prop_ro("hysteresis", &TargetProjection::hysteresis, "[m].")
      .def_prop_ro("blend", &TargetProjection::blend, "w [m].")
      .def_prop_ro("zones", &TargetProjection::zones)
      .def("reset", &TargetProjection::reset, "Forgets the held faces.");
}

}  // namespace agonist::bindings
