// The coupled executor's scene translation (prepare): the manikins, the collision world and the cable
// network (clip groups, clips, the marks a hand may take hold of), solved once for the initial shape.
#include <algorithm>
#include <filesystem>

#include "runtime/executor/internal/executor_impl.hpp"
#include "solver/cable/builders.hpp"

#ifndef MARIONETTE_STDLIB_DIR
#define MARIONETTE_STDLIB_DIR "stdlib"
#endif

namespace marionette::runtime {

namespace {

std::optional<Vector3d> group_dir(const Scene& s, std::size_t g) {
  return s.clip_groups[g].dir ? std::optional<Vector3d>(ev(*s.clip_groups[g].dir).normalized()) : std::nullopt;
}

// One pass of initial_clip_positions along the cables: every unplaced clip of a cable with a placed
// clip goes on the line through the nearest one. True when a clip was placed.
bool place_along_cables(const Scene& s, InitialClipLayout& L) {
  bool changed = false;
  for (std::size_t c = 0; c < s.cables.size(); ++c) {
    const std::vector<ClipSpec>& clips = s.cables[c].clips;
    for (std::size_t k = 0; k < clips.size(); ++k) {
      if (L.position[c][k]) continue;
      std::optional<std::size_t> nearest;
      for (std::size_t j = 0; j < clips.size(); ++j)
        if (L.position[c][j] && (!nearest || std::abs(clips[j].arc_length - clips[k].arc_length) <
                                                 std::abs(clips[*nearest].arc_length - clips[k].arc_length)))
          nearest = j;
      if (!nearest) continue;
      const Vector3d d = L.tangent[c][*nearest].value_or(Vector3d::UnitX());
      L.position[c][k] = *L.position[c][*nearest] + (clips[k].arc_length - clips[*nearest].arc_length) * d;
      L.tangent[c][k] = d;
      changed = true;
    }
  }
  return changed;
}

// One pass through the groups: an unplaced group with a placed clip goes to their mean, and its
// unplaced clips with it. True when a group was placed.
bool place_groups(const Scene& s, InitialClipLayout& L) {
  bool changed = false;
  for (std::size_t g = 0; g < s.clip_groups.size(); ++g) {
    if (L.group_position[g]) continue;
    Vector3d sum = Vector3d::Zero();
    int count = 0;
    for (const ClipRef& r : s.clip_groups[g].clips)
      if (L.position[r.cable][r.clip]) {
        sum += *L.position[r.cable][r.clip];
        if (!L.group_tangent[g]) L.group_tangent[g] = L.tangent[r.cable][r.clip];
        ++count;
      }
    if (count == 0) continue;
    L.group_position[g] = sum / count;
    // The group's unposed clips whose cables had no other placed clip sit at its origin.
    for (const ClipRef& r : s.clip_groups[g].clips)
      if (!L.position[r.cable][r.clip]) {
        L.position[r.cable][r.clip] = L.group_position[g];
        L.tangent[r.cable][r.clip] = group_dir(s, g) ? group_dir(s, g) : L.group_tangent[g];
      }
    changed = true;
  }
  return changed;
}

cable::ClipType cable_clip_type(ClipType t) {
  return t == ClipType::fixed  ? cable::ClipType::Fixed
         : t == ClipType::ring ? cable::ClipType::Ring
                               : cable::ClipType::Ball;
}

// A posed clip's frame (runtime convention): x = its dir (else the world x), z as close to its up as possible.
Matrix3d clip_frame(const ClipSpec& clip) {
  return frame_from(clip.dir ? ev(*clip.dir) : Vector3d::UnitX(),
                    clip.up ? std::optional<Vector3d>(ev(*clip.up)) : std::nullopt);
}

cable::CrossSection cross_section(const Section& x) {
  cable::CrossSection cross;
  switch (x.shape) {
    case SectionShape::circle: cross = cable::SolidCircle{x.diameter / 2}; break;
    case SectionShape::hollow_circle: cross = cable::HollowCircle{x.outer / 2, x.inner / 2}; break;
    case SectionShape::ellipse: cross = cable::Ellipse{x.width / 2, x.height / 2}; break;
    case SectionShape::hollow_ellipse: {
      const double k = x.width > 0 ? (x.width - 2 * x.wall) / x.width : 0.5;
      cross = cable::HollowEllipse{x.width / 2, x.height / 2, k};
      break;
    }
    case SectionShape::rectangle: cross = cable::Rectangle{x.width, x.height}; break;
    case SectionShape::hollow_rectangle: cross = cable::HollowRectangle{x.width, x.height, x.wall}; break;
  }
  return cross;
}

// The cable solver's segment: its stiffness from the effective values or from material and section.
std::string make_segment(const CableSpec& cs, const SegmentSpec& seg, cable::CableSegment& cseg) {
  cseg.name = seg.name;
  cseg.length = seg.length;
  if (seg.material.effective) {
    const auto& e = *seg.material.effective;
    cseg.stiffness = cable::make_stiffness(e.EA, e.EI1, e.EI2, e.GJ, e.linear_density);
  } else if (seg.material.isotropic && seg.section) {
    const auto& m = *seg.material.isotropic;
    auto k = cable::effective_stiffness(cable::Material{m.E, m.nu, m.density}, cross_section(*seg.section), seg.name);
    if (!k) return "cable " + cs.name + ": " + k.error().message;
    cseg.stiffness = k.value();
  } else {
    return "cable " + cs.name + " segment " + seg.name + ": material without a usable form";
  }
  if (cs.natural_curvature) cseg.natural_curvature = ev(*cs.natural_curvature);
  if (cs.natural_twist) cseg.natural_curvature.z() = *cs.natural_twist;
  return "";
}

}  // namespace

namespace exec {

InitialClipLayout initial_clip_positions(const Scene& s) {
  InitialClipLayout L;
  L.position.resize(s.cables.size());
  L.tangent.resize(s.cables.size());
  for (std::size_t c = 0; c < s.cables.size(); ++c) {
    L.position[c].resize(s.cables[c].clips.size());
    L.tangent[c].resize(s.cables[c].clips.size());
  }
  L.group_position.resize(s.clip_groups.size());
  L.group_tangent.resize(s.clip_groups.size());
  for (std::size_t g = 0; g < s.clip_groups.size(); ++g)
    if (s.clip_groups[g].position) L.group_position[g] = ev(*s.clip_groups[g].position);
  // Clips placed by their declaration.
  for (std::size_t c = 0; c < s.cables.size(); ++c)
    for (std::size_t k = 0; k < s.cables[c].clips.size(); ++k) {
      const ClipSpec& clip = s.cables[c].clips[k];
      if (clip.position) {
        L.position[c][k] = ev(*clip.position);
        L.tangent[c][k] = clip.dir ? std::optional<Vector3d>(ev(*clip.dir).normalized()) : std::nullopt;
      } else if (clip.group && L.group_position[*clip.group]) {
        L.position[c][k] = L.group_position[*clip.group];
        L.tangent[c][k] = group_dir(s, *clip.group);
      }
    }
  // Propagate along the cables and through the groups until nothing changes (each pass places at
  // least one more cable or group, or ends).
  for (bool changed = true; changed;) {
    const bool along = place_along_cables(s, L);
    const bool through = place_groups(s, L);
    changed = along || through;
  }
  return L;
}

}  // namespace exec

std::string AssemblyExecutor::Impl::prepare(const Scene& s, ModelLayout& layout) {
  scene = &s;
  // A scene without a manikin is a cable study: every frame is the cable solve, and `move` moves
  // clips as prescribed motions (a fixture, jig or gripper holds them).
  if (std::string e = prepare_manikins(s, layout); !e.empty()) return e;
  if (std::string e = prepare_environment(s); !e.empty()) return e;
  return prepare_cables(s, layout);
}

// The strength populations of men and women (docs/ergonomics.md): the strengths of the
// 50th-percentile member of each (a population's strengths do not scale with a manikin's own size:
// its joint torques do).
std::string AssemblyExecutor::Impl::prepare_populations(const manikin::BodyDescription& desc) {
  for (const auto& [member, population] :
       {std::pair{"male50", &men_strengths}, std::pair{"female50", &women_strengths}}) {
    Result<manikin::ManikinModel> model = manikin::build_family_member(desc, member);
    Result<ergonomics::StrengthPopulation> p = model ? ergonomics::population_from_model(model.value())
                                                     : Result<ergonomics::StrengthPopulation>(model.error());
    if (!p) return std::string("the strength population of ") + member + ": " + p.error().message;
    *population = std::move(p.value());
  }
  return "";
}

std::string AssemblyExecutor::Impl::prepare_manikins(const Scene& s, ModelLayout& layout) {
  const std::string stdlib = options.stdlib_dir.empty() ? std::string(MARIONETTE_STDLIB_DIR) : options.stdlib_dir;
  auto desc = manikin::load_body_description(std::filesystem::path(stdlib) / "manikin");
  if (!desc) return "manikin data: " + desc.error().message;
  if (!s.manikins.empty())
    if (std::string e = prepare_populations(desc.value()); !e.empty()) return "manikin data: " + e;
  for (std::size_t m = 0; m < s.manikins.size(); ++m) {
    const ManikinSpec& ms = s.manikins[m];
    // The body is scaled from sex, stature and mass (docs/manikin.md), always from the values the
    // script gives: a stdlib member (stdlib/manikins.task, whose numbers a test checks against
    // the families of stdlib/manikin/manikin.json), the same member with an override
    // (`male50(mass: 92 kg)`), `family(...)` or the script's own `manikin_model`.
    const manikin::Subject subject{ms.model.sex == "female" ? manikin::Sex::Female : manikin::Sex::Male,
                                   ms.model.stature, ms.model.mass};
    marionette::Result<manikin::ManikinModel> built =
        manikin::build_manikin(desc.value(), subject, ms.model.name == "family" ? "custom" : ms.model.name);
    if (!built) return "manikin " + ms.name + ": " + built.error().message;
    models.push_back(std::make_unique<manikin::ManikinModel>(std::move(built.value())));
    const manikin::ManikinModel& model = *models.back();
    postures.push_back(std::make_unique<posture::PostureSolver>(model));
    auto assessor = ergonomics::ErgonomicsEvaluator::create(model);
    if (!assessor) return "manikin " + ms.name + ": the ergonomic assessment: " + assessor.error().message;
    assessors.push_back(std::make_unique<ergonomics::ErgonomicsEvaluator>(std::move(assessor.value())));
    Body b;
    b.q = model.neutral_configuration();
    manikin::place_standing(model, b.q, ev(ms.position), ms.facing);
    b.feet_sliding = ms.feet_sliding;
    manikin::ManikinData data(model);
    manikin::forward_kinematics(model, data, b.q);
    b.feet = sole_places(model, data);
    st.bodies.push_back(std::move(b));
    ManikinLayout ml;
    ml.manikin = ms.name;
    for (int i = 0; i < model.dof(); ++i) {
      ml.joint_names.push_back(model.joint_name(i));
      ml.link_names.push_back(model.link_name(i));
      ml.joint_strengths.push_back({model.strength_positive(i), model.strength_negative(i)});
      ml.link_parents.push_back(model.parent(i));
    }
    for (const manikin::Capsule& c : model.capsules())
      ml.capsules.push_back({static_cast<std::uint32_t>(c.link), rv(c.a), rv(c.b), c.radius});
    ml.body_mass = model.total_mass();
    layout.manikins.push_back(ml);
  }
  return "";
}

std::string AssemblyExecutor::Impl::prepare_environment(const Scene& s) {
  for (const GeometrySpec& g : s.geometry) {
    marionette::Result<posture::ObstacleId> r = marionette::Error{""};
    switch (g.kind) {
      case GeometryKind::box: r = world.add_box(g.name, iso(em(g.rotation), ev(g.center)), ev(g.size)); break;
      case GeometryKind::sphere: r = world.add_sphere(g.name, ev(g.center), g.radius); break;
      case GeometryKind::cylinder: {
        const Matrix3d R = Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), ev(g.axis)).toRotationMatrix();
        r = world.add_cylinder(g.name, iso(R, ev(g.center)), g.radius, g.length);
        break;
      }
      case GeometryKind::capsule: {
        const Vector3d a = ev(g.from), b = ev(g.to);
        const Matrix3d R =
            Eigen::Quaterniond::FromTwoVectors(Vector3d::UnitZ(), (b - a).normalized()).toRotationMatrix();
        r = world.add_capsule(g.name, iso(R, 0.5 * (a + b)), g.radius, (b - a).norm());
        break;
      }
      case GeometryKind::plane: r = world.add_half_space(g.name, ev(g.normal), ev(g.normal).dot(ev(g.point))); break;
      case GeometryKind::mesh:
        r = world.add_mesh_file(g.name, iso(Matrix3d::Identity(), ev(g.at)), g.resolved_file, g.scale);
        break;
    }
    if (!r) return "geometry " + g.name + ": " + r.error().message;
  }
  return "";
}

std::string AssemblyExecutor::Impl::prepare_cables(const Scene& s, ModelLayout& layout) {
  cable::NetworkSpec net;
  net.contact.shapes = contact_shapes(s);
  std::vector<Isometry3d> group_pose(s.clip_groups.size(), Isometry3d::Identity());
  const InitialClipLayout layout0 = initial_clip_positions(s);
  if (std::string e = prepare_groups(s, layout0, net, group_pose); !e.empty()) return e;
  clip_index.assign(s.cables.size(), {});
  for (std::size_t c = 0; c < s.cables.size(); ++c)
    if (std::string e = prepare_cable(s, c, layout0, group_pose, net); !e.empty()) return e;
  group_mark.resize(net.groups.size());
  if (net.cables.empty()) return "";
  add_body_shapes(s, net);
  return start_cable_solver(s, std::move(net), layout);
}

// Clip groups. A group's origin is its declared pose, else the mean of its own clips' initial
// positions (initial_clip_positions); its mass sits at the origin plus `center_of_mass` (group
// frame). A free group is solved for (that pose is the initial guess); a prescribed one sits there.
// Without a declared dir the group frame takes the initial cable tangent of its first clip, so an
// unposed clip at the group origin (which has the group's orientation) continues its cable straight.
std::string AssemblyExecutor::Impl::prepare_groups(const Scene& s, const InitialClipLayout& layout0,
                                                   cable::NetworkSpec& net, std::vector<Isometry3d>& group_pose) {
  for (std::size_t g = 0; g < s.clip_groups.size(); ++g) {
    const ClipGroupSpec& gs = s.clip_groups[g];
    if (!layout0.group_position[g])
      return "clip_group " + gs.name +
             " has no pose and none of its clips has a position to place it by: give the group a pose or one of its "
             "cables a posed clip";
    const Vector3d p = *layout0.group_position[g];
    Vector3d dir = Vector3d::UnitX();
    if (gs.dir)
      dir = ev(*gs.dir);
    else if (layout0.group_tangent[g])
      dir = *layout0.group_tangent[g];
    const Matrix3d R = frame_from(dir, gs.up ? std::optional<Vector3d>(ev(*gs.up)) : std::nullopt);
    group_pose[g] = iso(R * runtime_to_cable(), p);
    cable::ClipGroupSpec cg;
    cg.name = gs.name;
    cg.free = gs.free;
    cg.pose = coupling::to_cable_pose(group_pose[g]);
    cg.mass = gs.mass.value_or(0.0);
    // The centre of mass is given in the runtime group frame (x = dir, z = up); the cable solver's
    // group frame is R · runtime_to_cable().
    if (gs.center_of_mass) cg.center_of_mass = runtime_to_cable().transpose() * ev(*gs.center_of_mass);
    net.groups.push_back(cg);
    group_free.push_back(gs.free ? 1 : 0);
  }
  return "";
}

// Cable c of the scene, its segments and the clips that are in the network: posed clips, clips of a
// group, and the marks a hand may take hold of (holdable_clips.hpp); any other mark is left out.
std::string AssemblyExecutor::Impl::prepare_cable(const Scene& s, std::size_t c, const InitialClipLayout& layout0,
                                                  const std::vector<Isometry3d>& group_pose, cable::NetworkSpec& net) {
  const CableSpec& cs = s.cables[c];
  cable::CableSpec spec;
  spec.name = cs.name;
  spec.elements = cs.elements.value_or(std::max(20, static_cast<int>(std::lround(cs.length / 0.0125))));
  for (const SegmentSpec& seg : cs.segments) {
    cable::CableSegment cseg;
    if (std::string e = make_segment(cs, seg, cseg); !e.empty()) return e;
    spec.segments.push_back(cseg);
  }
  set_cable_contact(s, cs, spec);
  const int cable_index = static_cast<int>(net.cables.size());
  net.cables.push_back(spec);
  for (std::size_t k = 0; k < cs.clips.size(); ++k) {
    const ClipSpec& clip = cs.clips[k];
    if (clip.is_mark() && !clip.may_be_held)
      clip_index[c].push_back(-1);
    else if (clip.is_mark())
      add_mark(s, c, k, layout0, cable_index, net);
    else
      add_clip(s, c, k, cable_index, group_pose, net);
  }
  return "";
}

// A mark a hand may take hold of: a massless free group of its own, at the initial layout's place
// and tangent (the first solve puts it where the cable passes), its clip fixed at the group origin;
// prescribed while held (sync_marks).
void AssemblyExecutor::Impl::add_mark(const Scene& s, std::size_t c, std::size_t k, const InitialClipLayout& layout0,
                                      int cable_index, cable::NetworkSpec& net) {
  const CableSpec& cs = s.cables[c];
  const ClipSpec& clip = cs.clips[k];
  const Vector3d p = layout0.position[c][k].value_or(Vector3d::Zero());
  const Vector3d t = layout0.tangent[c][k].value_or(Vector3d::UnitX());
  cable::ClipGroupSpec mark;
  mark.name = cs.name + "." + clip.name;
  mark.free = true;
  mark.mark = true;
  mark.pose = coupling::to_cable_pose(iso(frame_from(t, std::nullopt) * runtime_to_cable(), p));
  const int g = static_cast<int>(net.groups.size());
  net.groups.push_back(mark);
  group_free.push_back(1);
  group_mark.resize(net.groups.size());
  group_mark.back() = ClipRef{static_cast<std::uint32_t>(c), static_cast<std::uint32_t>(k)};
  cable::ClipSpec cc;
  cc.name = mark.name;
  cc.cable = cable_index;
  cc.arc_length = clip.arc_length;
  cc.type = cable::ClipType::Fixed;
  // Held where it is on the cable: a free sliding point would have no place (any arc length gives
  // the same energy), and the mesh cannot change its sliding while running.
  cc.sliding = false;
  cc.group = g;
  clip_index[c].push_back(static_cast<int>(net.clips.size()));
  clip_group.push_back(g);
  clip_in_group.push_back(Isometry3d::Identity());
  mark_type.push_back(cable_clip_type(clip.type));
  net.clips.push_back(cc);
}

// A posed clip or a clip of a group.
void AssemblyExecutor::Impl::add_clip(const Scene& s, std::size_t c, std::size_t k, int cable_index,
                                      const std::vector<Isometry3d>& group_pose, cable::NetworkSpec& net) {
  const CableSpec& cs = s.cables[c];
  const ClipSpec& clip = cs.clips[k];
  const int g = clip.group ? static_cast<int>(*clip.group) : -1;
  cable::ClipSpec cc;
  cc.name = cs.name + "." + clip.name;
  cc.cable = cable_index;
  cc.arc_length = clip.arc_length;
  cc.type = cable_clip_type(clip.type);
  cc.sliding = clip.sliding;
  cc.group = g;
  Isometry3d in_group = Isometry3d::Identity();
  if (g >= 0) {
    // In the group frame: at its declared pose, else at the group origin with the group's
    // orientation (the cables continue straight through a splice or a connector).
    if (clip.position)
      in_group = group_pose[static_cast<std::size_t>(g)].inverse() *
                 iso(clip_frame(clip) * runtime_to_cable(), ev(*clip.position));
    cc.pose = coupling::to_cable_pose(in_group);
  } else {
    cc.pose = coupling::to_cable_pose(iso(clip_frame(clip) * runtime_to_cable(), ev(*clip.position)));
  }
  clip_index[c].push_back(static_cast<int>(net.clips.size()));
  clip_group.push_back(g);
  clip_in_group.push_back(in_group);
  mark_type.push_back(cc.type);
  net.clips.push_back(cc);
}

// The network's model and solver, the initial shape and the layout's cable rows.
std::string AssemblyExecutor::Impl::start_cable_solver(const Scene& s, cable::NetworkSpec net, ModelLayout& layout) {
  auto m = cable::CableModel::create(std::move(net));
  if (!m) return "cables: " + m.error().message;
  cable_model = m.value();
  auto solver = cable::CableSolver::create(std::move(m.value()));
  if (!solver) return "cables: " + solver.error().message;
  cable = std::make_unique<cable::CableSolver>(std::move(solver.value()));
  // Friction frames are the executor's frames: the coupling's trial solves of one frame all start
  // from the friction the last accepted frame ended with (commit at the start of each frame, solve.cpp).
  cable->set_explicit_friction_frames(true);
  const cable::SolveReport r = cable->solve();
  if (!r.ok())
    return std::string("the initial cable shape does not solve (") + cable::to_string(r.status) + "): " + r.message;
  st.clip_poses.resize(cable->model().spec().clips.size());
  st.group_poses.resize(cable->model().spec().groups.size());
  st.snapped.assign(st.clip_poses.size(), -1);
  st.mark_fixed.assign(st.group_poses.size(), 0);
  read_cable_poses();
  const std::vector<cable::ClipWrench> w = cable->clip_wrenches();
  for (std::size_t c = 0; c < s.cables.size(); ++c) {
    CableLayout cl;
    cl.cable = s.cables[c].name;
    const cable::CableShape shape = cable->shape(static_cast<int>(c));
    cl.node_arc_lengths = shape.arc_length;
    const std::vector<cable::CableSegment>& segments = cable->model().spec().cables[c].segments;
    for (std::size_t k = 0; k < segments.size() && k < s.cables[c].segments.size(); ++k) {
      const cable::EffectiveStiffness& e = segments[k].stiffness;
      const std::optional<Section>& section = s.cables[c].segments[k].section;
      cl.segments.push_back({e.stretch, e.bend_1, e.bend_2, e.twist, e.linear_density,
                             rv(segments[k].natural_curvature),
                             section ? std::optional<double>(section->radius()) : std::nullopt});
    }
    for (std::size_t k = 0; k < s.cables[c].clips.size(); ++k) {
      const int n = clip_index[c][k];
      cl.clip_positions.push_back(n >= 0 ? rv(clip_runtime_pose(n).translation())
                                         : mark_pose(shape, s.cables[c].clips[k].arc_length).position);
      cl.clip_wrenches.push_back(n >= 0 ? std::optional<Wrench>(Wrench{rv(-w[static_cast<std::size_t>(n)].force),
                                                                       rv(-w[static_cast<std::size_t>(n)].torque)})
                                        : std::nullopt);
    }
    layout.cables.push_back(cl);
  }
  return "";
}

}  // namespace marionette::runtime
