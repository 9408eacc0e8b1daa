// One coupled solve of a frame (solve_once): the posture problem of every manikin that takes part
// (feet, gaze, supports, reaching hands, held clips and their loads), the coupled cable + posture
// fixed point (or the postures alone without cables), and the solved state taken over.
#include <algorithm>

#include "runtime/executor/internal/executor_impl.hpp"

namespace marionette::runtime {

namespace {

// A palm bearing on a support surface.
void add_support(const Support& s, int h, posture::PostureProblem& p) {
  posture::SupportContact sc;
  sc.label = h == 0 ? "right_hand" : "left_hand";
  sc.frame = palm_frame(h);
  sc.surface_point = s.point;
  sc.surface_normal = s.normal;
  if (!s.obstacle.empty()) sc.exempt_obstacles.push_back(s.obstacle);
  p.supports.push_back(sc);
  // `at`: the palm rests at that point (within 5 mm), not anywhere on the plane.
  if (s.at) p.guided_points.push_back({sc.label + " support point", palm_frame(h), Vector3d::Zero(), s.point, 0.005});
}

}  // namespace

const Eigen::VectorXd& AssemblyExecutor::Impl::roll_start(std::size_t m) const {
  return roll_hint.size() > m && roll_hint[m].size() > 0 ? roll_hint[m] : st.bodies[m].q;
}

// A manikin takes part in the frame when the operation concerns it, when its hands feel the cable
// (it may change), or when it has no state yet; the others stand still.
bool AssemblyExecutor::Impl::takes_part(std::size_t m, const Step& step) const {
  const Body& b = st.bodies[m];
  bool active = st.involved[m] != 0 || !b.last || b.cable_on_body;
  for (int h = 0; h < 2; ++h) {
    const Hold& hold = b.hands[static_cast<std::size_t>(h)];
    if (hold.active && st.snapped[static_cast<std::size_t>(net(hold.clip))] < 0) active = true;
  }
  for (const auto& [reach, target] : step.reach)
    if (reach.manikin == static_cast<int>(m)) active = true;
  for (const PalmGuide& g : step.palm_guides)
    if (g.manikin == static_cast<int>(m)) active = true;
  return active;
}

NextResult AssemblyExecutor::Impl::solve_once(const Step& step, Frame& frame, bool with_gaze, bool& gaze_failed) {
  std::vector<coupling::ManikinPart> parts;
  std::vector<int> part_manikin;
  bool any_gaze = false;
  // The snap force's source for the record: the fixture the clip is snapped into.
  const std::string snap_source =
      st.snap_fixture >= 0 ? scene->fixtures.at(static_cast<std::size_t>(st.snap_fixture)).name : std::string();
  for (std::size_t m = 0; m < st.bodies.size(); ++m) {
    if (!takes_part(m, step)) continue;
    parts.push_back(make_part(m, step, with_gaze, any_gaze, snap_source));
    part_manikin.push_back(static_cast<int>(m));
  }
  const coupling::CoupledSceneResult r = solve_parts(parts, step);
  if (!r.converged) return failure(r, part_manikin, any_gaze, gaze_failed, step);
  if (!r.tight)
    frame.notes.push_back("coupling stopped after " + std::to_string(r.iterations) +
                          " iterations at a clip pose change of " + num(r.pose_change) +
                          " m and a relative wrench change of " + num(r.wrench_change) +
                          " (strict: 1e-06; accepted: 1e-04 m, 1e-03)");
  if (cable && r.cable.ok() && !r.cable.stable)
    frame.notes.push_back("the cable equilibrium is unstable (" + std::to_string(r.cable.negative_eigenvalues) +
                          " negative eigenvalues)");
  double posture_residual = 0.0;
  bool posture_ok = true;
  take_postures(r, part_manikin, posture_residual, posture_ok);
  if (cable) read_cable_poses();
  st.time += step.dt;
  fill(frame, step, r.iterations, r.pose_change, r.wrench_change, r.cable_iterations, r.posture_iterations,
       cable ? &r.cable : nullptr, posture_residual, posture_ok);
  for (SolverStats& s : frame.solvers) {
    if (s.solver == "coupling") {
      s.converged = r.tight;
      s.extra["cable_solves"] = r.cable_solves;
    }
    // CPU time of this solve (a retried frame's failed attempts count in the frame's cpu_time only).
    if (s.solver == "cable") s.cpu_time = r.cable_cpu_time;
    if (s.solver == "posture") s.cpu_time = r.posture_cpu_time;
  }
  return {step.last ? NextKind::last_frame : NextKind::frame, ""};
}

// Manikin m's posture problem for the frame.
coupling::ManikinPart AssemblyExecutor::Impl::make_part(std::size_t m, const Step& step, bool with_gaze, bool& any_gaze,
                                                        const std::string& snap_source) {
  const Body& b = st.bodies[m];
  coupling::ManikinPart part;
  part.solver = postures[m].get();
  posture::PostureProblem& p = part.problem;
  p.world = &world;
  p.clearance.margin = 0.005;
  p.weights.previous_posture = 0.5;
  p.settings.explain_infeasibility = step.explain_infeasibility;
  add_feet(m, step, p);
  if (with_gaze && b.gaze) {
    // The point looked at stays inside the gaze cone: a point on the eyes' x axis at the target's
    // distance is guided to the target within distance · sin(cone).
    manikin::ManikinData data(*models[m]);
    manikin::forward_kinematics(*models[m], data, b.q);
    const int fe = models[m]->frame_index("eyes").value();
    const double d = std::max(0.2, (*b.gaze - data.frame_position[static_cast<std::size_t>(fe)]).norm());
    p.guided_points.push_back({"gaze", "eyes", Vector3d(d, 0, 0), *b.gaze, d * std::sin(kGazeCone)});
    any_gaze = true;
  }
  for (const PalmGuide& g : step.palm_guides)
    if (g.manikin == static_cast<int>(m))
      p.guided_points.push_back({hand_label(g.manikin, g.hand) + " to its support", palm_frame(g.hand),
                                 Vector3d::Zero(), g.point, g.tolerance});
  for (int h = 0; h < 2; ++h) add_hand(m, h, step, snap_source, part);
  add_easing_loads(m, step, p);
  if (m < body_shapes.size()) part.body = body_shapes[m];
  if (b.have_posture)
    part.start = b.warm;
  else
    part.start.configuration = b.q;
  part.start.previous_configuration = b.q;
  return part;
}

// The soles on their floors; sliding feet within their step bound.
void AssemblyExecutor::Impl::add_feet(std::size_t m, const Step& step, posture::PostureProblem& p) const {
  const Body& b = st.bodies[m];
  for (int f = 0; f < 2; ++f) {
    const FootPlace& fp = b.feet[static_cast<std::size_t>(f)];
    const double floor = b.foot_floor[static_cast<std::size_t>(f)].value_or(scene->floor_z.value_or(0.0));
    if (!b.foot_on[static_cast<std::size_t>(f)].empty())
      for (const char* link : {"foot", "toes"})
        p.clearance.exempt_links.push_back(std::string(f == 0 ? "right_" : "left_") + link);
    p.feet.push_back(
        {f == 0 ? "right_foot" : "left_foot", sole_frame(f), floor, 0.6, b.feet_sliding, fp.x, fp.y, fp.yaw});
    if (b.feet_sliding && step.bound_steps)
      p.guided_points.push_back({std::string(f == 0 ? "right" : "left") + " foot step", sole_frame(f), Vector3d::Zero(),
                                 Vector3d(fp.x, fp.y, floor), std::max(kFootStep, kFootSpeed * step.dt)});
  }
}

// Hand h of manikin m: its support, its reach, or the clip it holds.
void AssemblyExecutor::Impl::add_hand(std::size_t m, int h, const Step& step, const std::string& snap_source,
                                      coupling::ManikinPart& part) {
  const Body& b = st.bodies[m];
  if (b.supports[static_cast<std::size_t>(h)].active)
    add_support(b.supports[static_cast<std::size_t>(h)], h, part.problem);
  const bool reaching = add_reach(m, h, step, part.problem);
  if (reaching || !b.hands[static_cast<std::size_t>(h)].active) return;
  add_held(m, h, step, snap_source, part);
}

// The grip target of a hand reaching for its clip; false when hand h of manikin m does not reach.
bool AssemblyExecutor::Impl::add_reach(std::size_t m, int h, const Step& step, posture::PostureProblem& p) {
  bool reaching = false;
  for (const auto& [reach, target] : step.reach)
    if (reach.manikin == static_cast<int>(m) && reach.hand == h) {
      // The hand may roll about the clip's dir while it approaches: the posture chooses the
      // grip's roll, which the grasp keeps.
      // With `free about` an axis the hand turns about that one instead.
      const posture::RotationFreedom approach_freedom =
          reach.hold.free_axis ? freedom_of(reach.hold) : posture::RotationFreedom::about_z;
      if (step.reach_tolerance > 1e-3) {
        p.guided_points.push_back({hand_label(static_cast<int>(m), h), grip_frame(h), Vector3d::Zero(),
                                   target.translation(), step.reach_tolerance});
      } else if (reach.hold.free_axis && approach_freedom != posture::RotationFreedom::none) {
        // At the clip with `free about`: turned about the axis through the clip point, as when held.
        const Isometry3d clip_rt = clip_runtime_pose(net(reach.hold.clip));
        p.frame_targets.push_back(
            {hand_label(static_cast<int>(m), h), grip_frame(h),
             free_axis_grip_target(static_cast<int>(m), h, reach.hold, clip_rt, approach_freedom, roll_start(m)),
             approach_freedom});
        free_axis_targets.push_back(
            {static_cast<int>(m), h, -(reach.hold.grip.transpose() * ev(reach.hold.offset)), clip_rt.translation()});
      } else {
        p.frame_targets.push_back({hand_label(static_cast<int>(m), h), grip_frame(h), target, approach_freedom});
      }
      reaching = true;
    }
  return reaching;
}

// A held clip: the grip's target (exact, within the path tolerance, or turning `free about` an
// axis), the clip the hand feels, a moved clip's pose for the cable, the snap force.
void AssemblyExecutor::Impl::add_held(std::size_t m, int h, const Step& step, const std::string& snap_source,
                                      coupling::ManikinPart& part) {
  posture::PostureProblem& p = part.problem;
  const Hold& hold = st.bodies[m].hands[static_cast<std::size_t>(h)];
  const int n = net(hold.clip);
  const Isometry3d c2g = clip_to_grip(hold);
  const bool moved = step.moved && *step.moved == hold.clip;
  const Isometry3d clip_rt = moved ? step.clip_target : clip_runtime_pose(n);
  const std::size_t holder_count = holders(hold.clip).size();
  const posture::RotationFreedom freedom = freedom_of(hold);
  // Lever of the axis points (kGuideLever, clip_axis_points): a path tolerance t lets the clip turn by about t / lever, so a long
  // lever keeps the orientation close to the path's while the position may deviate by t (a
  // short one gave large rotations, over which the linearised cable torque is poor and the
  // fixed point iteration stalls).
  if (moved && step.tolerance > 0 && (holder_count == 1 || step.relax_two_hands) &&
      freedom == posture::RotationFreedom::none) {
    // The clip may deviate from the path by the tolerance: its point and two axis points are guided.
    const Isometry3d g2c = c2g.inverse();
    for (const Vector3d& o : clip_axis_points())
      p.guided_points.push_back({"clip", grip_frame(h), g2c * o, clip_rt * o, step.tolerance});
  } else if (freedom != posture::RotationFreedom::none && freedom != posture::RotationFreedom::free) {
    p.frame_targets.push_back({hand_label(static_cast<int>(m), h), grip_frame(h),
                               free_axis_grip_target(static_cast<int>(m), h, hold, clip_rt, freedom, roll_start(m)),
                               freedom});
    free_axis_targets.push_back(
        {static_cast<int>(m), h, -(hold.grip.transpose() * ev(hold.offset)), clip_rt.translation()});
  } else {
    p.frame_targets.push_back({hand_label(static_cast<int>(m), h), grip_frame(h), clip_rt * c2g, freedom});
  }
  coupling::HeldClip hc;
  hc.handle = handle_of(n);
  hc.hand_frame = grip_frame(h);
  // grip -> clip (runtime) -> clip (cable) -> handle
  hc.hand_to_clip = c2g.inverse() * runtime_to_cable_iso() * clip_offset(n).inverse();
  hc.share = 1.0 / static_cast<double>(holder_count);
  hc.loaded = st.snapped[static_cast<std::size_t>(n)] < 0;
  hc.source = scene->clip_name(hold.clip);
  part.held.push_back(hc);
  if (moved && cable) set_cable_pose(hc.handle, coupling::to_cable_pose(handle_for(n, clip_rt)));
  if (step.snap_force.squaredNorm() > 0) {
    posture::ExternalLoad snap;
    snap.label = "snap";
    snap.kind = "snap";
    snap.source = snap_source;
    snap.frame = grip_frame(h);
    snap.constant.force = step.snap_force * hc.share;
    p.loads.push_back(snap);
  }
}

// The loads of hands that let go, easing off over the release frames.
void AssemblyExecutor::Impl::add_easing_loads(std::size_t m, const Step& step, posture::PostureProblem& p) const {
  if (step.release_scale <= 0) return;
  for (const EasingLoad& e : st.easing)
    if (e.manikin == static_cast<int>(m)) {
      posture::ExternalLoad load;
      load.label = "letting go";
      load.kind = "letting_go";
      load.source = e.source;
      load.frame = grip_frame(e.hand);
      load.constant.force = step.release_scale * e.force;
      load.constant.torque = step.release_scale * e.torque;
      p.loads.push_back(load);
    }
}

// The coupled solve of the parts; without cables the postures alone.
coupling::CoupledSceneResult AssemblyExecutor::Impl::solve_parts(std::vector<coupling::ManikinPart>& parts,
                                                                 const Step& step) {
  // A moved clip that no hand holds is prescribed: the cable is solved with it at the target.
  if (step.moved && cable && holders(*step.moved).empty()) {
    const int n = net(*step.moved);
    set_cable_pose(handle_of(n), coupling::to_cable_pose(handle_for(n, step.clip_target)));
  }
  coupling::CouplingSettings cs;
  cs.feedback = st.feedback;
  cs.max_iterations = options.max_coupling_iterations;
  cs.acceptable_position = 1e-4;
  cs.acceptable_wrench = 1e-3;
  coupling::CoupledSceneResult r;
  if (cable) return coupling::solve_scene(scene_workspace, *cable, parts, cs, &st.cable_log);
  r.converged = true;
  r.iterations = 1;
  r.manikins.resize(parts.size());
  for (std::size_t t = 0; t < parts.size() && r.converged; ++t) {
    const double posture_start = coupling::process_cpu_seconds();
    r.manikins[t].posture = parts[t].solver->solve(parts[t].problem, parts[t].start);
    r.posture_cpu_time += coupling::process_cpu_seconds() - posture_start;
    r.posture_iterations += r.manikins[t].posture.iterations;
    if (!r.manikins[t].posture.ok()) {
      r.converged = false;
      r.failed_manikin = static_cast<int>(t);
      r.message = posture::failure_text(r.manikins[t].posture);
    }
  }
  return r;
}

// A frame that did not converge: why, and the cable back where the last converged frame left it.
NextResult AssemblyExecutor::Impl::failure(const coupling::CoupledSceneResult& r, const std::vector<int>& part_manikin,
                                           bool any_gaze, bool& gaze_failed, const Step& step) {
  std::string m = r.message;
  if (r.failed_manikin >= 0) {
    for (const auto& inf : r.manikins[static_cast<std::size_t>(r.failed_manikin)].posture.infeasibility)
      if (m.find(inf.explanation) == std::string::npos) m += "; " + inf.explanation;
    if (st.bodies.size() > 1)
      m = "manikin " +
          scene->manikins[static_cast<std::size_t>(part_manikin[static_cast<std::size_t>(r.failed_manikin)])].name +
          ": " + m;
    // Any posture failure with a gaze may be the gaze's: its cone row is curved, and a step that
    // leaves the cone can end the solve "stuck at a minimum of the constraint violation" with
    // nothing in the message that names it (family_loads with feedback off, female95's grasp).
    gaze_failed = any_gaze;
  }
  if (cable && !r.cable.ok() && m.find("cable") == std::string::npos) m += "; cable: " + r.cable.message;
  if (step.moved) m += " (at " + num(step.parameter * 100, 3) + " % of the motion)";
  // Keep the cable where the last converged frame left it.
  if (cable) write_cable_poses();
  return {NextKind::failed, m};
}

// The solved postures become the manikins' state (and the sliding feet's new places).
void AssemblyExecutor::Impl::take_postures(const coupling::CoupledSceneResult& r, const std::vector<int>& part_manikin,
                                           double& posture_residual, bool& posture_ok) {
  for (std::size_t t = 0; t < part_manikin.size(); ++t) {
    const std::size_t m = static_cast<std::size_t>(part_manikin[t]);
    Body& b = st.bodies[m];
    const posture::PostureResult& pr = r.manikins[t].posture;
    posture_residual = std::max(posture_residual, pr.max_equality_violation);
    posture_ok = posture_ok && pr.ok();
    b.q = pr.configuration;
    b.warm = posture::warm_start(pr);
    b.have_posture = true;
    if (b.feet_sliding) {
      manikin::ManikinData data(*models[m]);
      manikin::forward_kinematics(*models[m], data, b.q);
      b.feet = sole_places(*models[m], data);
    }
    b.last = manikin_frame(static_cast<int>(m), pr);
  }
}

}  // namespace marionette::runtime
