// The coupled executor's cable contact (docs/solver-cable.md §9a, docs/language.md "Contact"): the
// scene's solids as the cable solver's contact shapes, each cable's radius and friction, and the
// contact forces of a frame.
#include <algorithm>

#include "runtime/executor/executor_impl.hpp"
#include "solver/posture/triangle_mesh.hpp"

namespace marionette::runtime::exec {

std::vector<geometry::Shape> contact_shapes(const Scene& s) {
  std::vector<geometry::Shape> out;
  auto add = [&](geometry::Shape shape, const std::string& name, std::optional<double> friction) {
    shape.name = name;
    shape.friction = friction.value_or(0.0);
    shape.friction_from_cable = !friction;
    out.push_back(std::move(shape));
  };
  if (s.floor_z) add(geometry::Shape::plane(Vector3d(0, 0, *s.floor_z), Vector3d::UnitZ()), "floor", s.floor_friction);
  for (const GeometrySpec& g : s.geometry) {
    switch (g.kind) {
      case GeometryKind::box:
        add(geometry::Shape::box(ev(g.center), ev(g.size), 0.0, em(g.rotation)), g.name, g.friction);
        break;
      case GeometryKind::sphere: add(geometry::Shape::sphere(ev(g.center), g.radius), g.name, g.friction); break;
      case GeometryKind::cylinder:
        add(geometry::Shape::cylinder(ev(g.center), ev(g.axis), g.radius, g.length), g.name, g.friction);
        break;
      case GeometryKind::capsule:
        add(geometry::Shape::capsule(ev(g.from), ev(g.to), g.radius), g.name, g.friction);
        break;
      case GeometryKind::plane: add(geometry::Shape::plane(ev(g.point), ev(g.normal)), g.name, g.friction); break;
      case GeometryKind::mesh: {
        // The file as the collision world loads it (its errors are reported there), placed at `at`.
        const Result<posture::TriangleMesh> mesh = posture::load_mesh_file(g.resolved_file, g.scale);
        if (!mesh.ok()) break;
        std::vector<Vector3d> vertices;
        vertices.reserve(mesh.value().vertices.size());
        for (const Vector3d& v : mesh.value().vertices) vertices.push_back(v + ev(g.at));
        std::shared_ptr<const geometry::TriangleSurface> surface;
        if (geometry::TriangleSurface::make(std::move(vertices), mesh.value().triangles, surface)) break;
        add(geometry::Shape::mesh(std::move(surface)), g.name, g.friction);
        break;
      }
    }
  }
  return out;
}

double section_radius(const SegmentSpec& seg) { return seg.section ? seg.section->radius() : 0.0; }

void set_cable_contact(const CableSpec& cs, cable::CableSpec& spec) {
  spec.contact = cs.contact;
  spec.friction = cs.friction.value_or(kDefaultCableFriction);
  spec.contact_radius = 0.0;
  for (std::size_t k = 0; k < cs.segments.size() && k < spec.segments.size(); ++k)
    spec.segments[k].contact_radius = section_radius(cs.segments[k]);
}

}  // namespace marionette::runtime::exec

namespace marionette::runtime {

// The cable solver's contact forces on the frame's cables (nothing when no cable touches a solid).
void AssemblyExecutor::Impl::fill_cable_contacts(Frame& frame) const {
  const std::vector<geometry::Shape>& shapes = cable->model().spec().contact.shapes;
  if (shapes.empty()) return;
  for (const cable::ContactForce& f : cable->contact_forces()) {
    if (f.cable < 0 || static_cast<std::size_t>(f.cable) >= frame.cables.size()) continue;
    CableContactFrame c;
    c.geometry = shapes[static_cast<std::size_t>(f.shape)].name;
    c.node = static_cast<std::uint32_t>(f.node);
    c.arc_length = f.arc_length;
    c.point = rv(f.point);
    c.normal_force = rv(f.normal_force * f.normal);
    c.friction_force = rv(f.friction_force);
    c.gap = f.gap;
    frame.cables[static_cast<std::size_t>(f.cable)].contacts.push_back(c);
  }
}

}  // namespace marionette::runtime
