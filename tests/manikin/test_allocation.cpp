// The hot path allocates nothing: global operator new and (through the linker's --wrap=malloc,
// see CMakeLists.txt) every malloc call from our objects and the static library, which is where
// Eigen's heap allocations go, are counted while the evaluation runs.
// The replaced operator new/delete pair malloc with free; GCC cannot see that when it inlines them.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "tests/manikin/manikin_test_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

extern "C" void* __real_malloc(std::size_t size);
extern "C" void* __wrap_malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __real_malloc(size);
}

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace marionette::manikin {
namespace {

TEST(ManikinHotPath, AllocatesNothing) {
  const ManikinModel model = testing::family("male50");
  ManikinData data(model);
  const Eigen::VectorXd q = testing::random_configuration(model, 91);
  const std::vector<ExternalWrench> wrenches = {
      {testing::frame_id(model, "right_hand_grip"), {1, 2, 3}, {0.1, 0.2, 0.3}, Eigen::Vector3d::Zero()},
      {testing::frame_id(model, "left_sole"), {0, 0, 300}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()}};
  Matrix6Xd J(6, model.dof());
  g_allocations = 0;
  g_counting = true;
  for (int repeat = 0; repeat < 3; ++repeat) {
    forward_kinematics(model, data, q);
    compute_frame_jacobians(model, data);
    compute_com_jacobian(model, data);
    const bool ok = compute_static_torques_and_derivatives(model, data, wrenches).ok();
    compute_wrench_jacobian(model, data, wrenches[0], J);
    const double load = model.load(10, data.tau[10]);
    if (!ok || !(load == load)) break;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  // The counter does see allocations, both through new and through Eigen's malloc.
  g_counting = true;
  {
    Eigen::MatrixXd m = Eigen::MatrixXd::Random(model.dof(), model.dof());
    EXPECT_GT(m.size(), 0);
  }
  const long after_eigen = g_allocations.load();
  {
    std::vector<int> v(100, 1);
    EXPECT_EQ(v[5], 1);
  }
  g_counting = false;
  EXPECT_GE(after_eigen, 1);
  EXPECT_GE(g_allocations.load(), 2);
}

}  // namespace
}  // namespace marionette::manikin
