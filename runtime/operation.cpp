#include "runtime/operation.hpp"

#include "runtime/executor.hpp"

namespace marionette::runtime {

const char* operation_name(const OperationKind& kind) {
  return std::visit([](const auto& k) { return std::decay_t<decltype(k)>::name; }, kind);
}

namespace {

class EmptySnapshot final : public ExecutorSnapshot {
 public:
  std::unique_ptr<ExecutorSnapshot> clone() const override { return std::make_unique<EmptySnapshot>(); }
};

}  // namespace

std::unique_ptr<ExecutorSnapshot> UnavailableExecutor::snapshot() const { return std::make_unique<EmptySnapshot>(); }

}  // namespace marionette::runtime
