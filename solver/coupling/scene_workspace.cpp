#include "solver/coupling/internal/scene_workspace.hpp"

namespace marionette::coupling {

namespace {

bool same_handle(const cable::Handle& a, const cable::Handle& b) { return a.kind == b.kind && a.index == b.index; }

bool same_key(const std::vector<scene::PartKey>& key, const std::vector<ManikinPart>& parts) {
  if (key.size() != parts.size()) return false;
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const manikin::ManikinModel& model = parts[t].solver->model();
    if (key[t].model != &model || key[t].dof != model.dof() || key[t].frames != model.frame_count() ||
        key[t].held.size() != parts[t].held.size())
      return false;
    for (std::size_t i = 0; i < parts[t].held.size(); ++i) {
      const scene::HeldKey& k = key[t].held[i];
      const HeldClip& h = parts[t].held[i];
      if (!same_handle(k.handle, h.handle) || k.hand_frame != h.hand_frame) return false;
      auto f = model.frame_index(h.hand_frame);  // the same index (a model rebuilt at the same address)
      if (!f || f.value() != k.frame) return false;
    }
  }
  return true;
}

// The unique handles over all manikins and their first holder (every hand frame known).
void build_tables(SceneWorkspace::Tables& w, const std::vector<ManikinPart>& parts) {
  w.slots.clear();
  w.handles.clear();
  w.holders.assign(parts.size(), {});
  for (std::size_t t = 0; t < parts.size(); ++t) {
    for (std::size_t i = 0; i < parts[t].held.size(); ++i) {
      const HeldClip& h = parts[t].held[i];
      const auto f = parts[t].solver->model().frame_index(h.hand_frame);
      int s = -1;
      for (std::size_t k = 0; k < w.slots.size(); ++k)
        if (same_handle(w.slots[k].handle, h.handle)) s = static_cast<int>(k);
      if (s < 0) {
        w.slots.push_back({h.handle, t, i, f.value()});
        s = static_cast<int>(w.slots.size()) - 1;
      }
      w.holders[t].push_back({t, i, f.value(), s});
    }
  }
  for (const scene::HandleSlot& s : w.slots) w.handles.push_back(s.handle);
}

}  // namespace

std::optional<UnknownHandFrame> unknown_hand_frame(const std::vector<ManikinPart>& parts) {
  for (std::size_t t = 0; t < parts.size(); ++t)
    for (const HeldClip& h : parts[t].held)
      if (!parts[t].solver->model().frame_index(h.hand_frame)) return UnknownHandFrame{t, h.hand_frame};
  return std::nullopt;
}

Eigen::Isometry3d SceneWorkspace::Tables::hand_pose(std::size_t part, int frame) const {
  Eigen::Isometry3d hand = Eigen::Isometry3d::Identity();
  hand.linear() = data[part].frame_rotation[static_cast<std::size_t>(frame)];
  hand.translation() = data[part].frame_position[static_cast<std::size_t>(frame)];
  return hand;
}

SceneWorkspace::SceneWorkspace() = default;
SceneWorkspace::~SceneWorkspace() = default;
SceneWorkspace::SceneWorkspace(const SceneWorkspace&) {}
SceneWorkspace& SceneWorkspace::operator=(const SceneWorkspace& other) {
  if (this != &other) tables_.reset();
  return *this;
}
SceneWorkspace::SceneWorkspace(SceneWorkspace&&) noexcept = default;
SceneWorkspace& SceneWorkspace::operator=(SceneWorkspace&&) noexcept = default;

int SceneWorkspace::builds() const { return builds_; }

Result<SceneWorkspace::Tables*> SceneWorkspace::prepare(const std::vector<ManikinPart>& parts) {
  if (tables_ && same_key(tables_->key, parts)) return tables_.get();
  if (const auto unknown = unknown_hand_frame(parts)) {
    tables_.reset();
    return Error{"unknown hand frame '" + unknown->frame + "'"};
  }
  auto w = std::make_unique<Tables>();
  w->data.reserve(parts.size());
  for (const ManikinPart& part : parts) w->data.emplace_back(part.solver->model());
  build_tables(*w, parts);
  for (std::size_t t = 0; t < parts.size(); ++t) {
    const manikin::ManikinModel& model = parts[t].solver->model();
    scene::PartKey k{&model, model.dof(), model.frame_count(), {}};
    for (std::size_t i = 0; i < parts[t].held.size(); ++i)
      k.held.push_back({parts[t].held[i].handle, parts[t].held[i].hand_frame, w->holders[t][i].frame});
    w->key.push_back(std::move(k));
  }
  tables_ = std::move(w);
  ++builds_;
  return tables_.get();
}

}  // namespace marionette::coupling
