// agonist._core: the bindings of include/agonist/arm/zones.hpp: link capsules and the zone barrier.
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
