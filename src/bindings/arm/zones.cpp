// agonist._core: the bindings of include/agonist/arm/zones.hpp: link capsules, zones and the
// zone barrier.
#include "agonist/arm/zones.hpp"
#include "common.hpp"

namespace agonist::bindings {

void bind_zones(nb::module_& m) {
  nb::class_<LinkCapsule>(m, "LinkCapsule", "A link as a capsule: a segment [m] in a frame's coordinates and a radius [m].")
      .def("__init__", [](LinkCapsule* self, std::string frame, const Eigen::Vector3d& start, const Eigen::Vector3d& end,
                          double radius) { new (self) LinkCapsule{std::move(frame), start, end, radius}; },
           "frame"_a, "start"_a, "end"_a, "radius"_a)
      .def_ro("frame", &LinkCapsule::frame)
      .def_prop_ro("start", [](const LinkCapsule& c) { return Eigen::Vector3d(c.start); }, "[m], in the frame.")
      .def_prop_ro("end", [](const LinkCapsule& c) { return Eigen::Vector3d(c.end); }, "[m], in the frame.")
      .def_ro("radius", &LinkCapsule::radius, "[m].");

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

  nb::class_<ZoneBarrier, Task>(m, "ZoneBarrier",
                                "Keep-out and keep-in zones against link capsules: a passive, bounded barrier on the\n"
                                "nearest points of every (capsule, zone) pair (docs/theory.md, \"Zones\").")
      .def("__init__", [](ZoneBarrier* self, const RobotModel& model, std::vector<LinkCapsule> capsules,
                          std::vector<Zone> zones, double margin, double max_force, double stiffness, double damping,
                          std::string name) {
             ZoneBarrierOptions options;
             options.margin = margin;
             options.max_force = max_force;
             options.stiffness = stiffness;
             options.damping = damping;
             new (self) ZoneBarrier(model, std::move(capsules), std::move(zones), options, std::move(name));
           }, "model"_a, "capsules"_a, "zones"_a, "margin"_a = ZoneBarrierOptions{}.margin,
           "max_force"_a = ZoneBarrierOptions{}.max_force, "stiffness"_a = ZoneBarrierOptions{}.stiffness,
           "damping"_a = ZoneBarrierOptions{}.damping, "name"_a = "zones",
           "margin delta [m], max_force F_max [N], stiffness k [N/m] (0: F_max / delta), damping b [N s/m]\n"
           "(negative: 0.05 s x k).")
      .def_prop_ro("capsules", &ZoneBarrier::capsules)
      .def_prop_ro("zones", &ZoneBarrier::zones)
      .def_prop_ro("margin", [](const ZoneBarrier& b) { return b.options().margin; }, "delta [m].")
      .def_prop_ro("max_force", [](const ZoneBarrier& b) { return b.options().max_force; }, "F_max [N].")
      .def_prop_ro("stiffness", [](const ZoneBarrier& b) { return b.options().stiffness; }, "k [N/m].")
      .def_prop_ro("damping", [](const ZoneBarrier& b) { return b.options().damping; }, "b [N s/m].")
      .def("clearance", [](const ZoneBarrier& b) { return VectorX(b.clearance()); },
           "Each pair's clearance at the last tick [m] (capsule i, zone j at i * zones + j).")
      .def("force", [](const ZoneBarrier& b) { return VectorX(b.force()); },
           "Each pair's force along its normal at the last tick [N].")
      .def("spring_force", &ZoneBarrier::spring_force, "clearance"_a, "f(d) [N] for a clearance d [m].")
      .def("potential", &ZoneBarrier::potential, "clearance"_a, "V(d) [J] for a clearance d [m].");
}

}  // namespace agonist::bindings
