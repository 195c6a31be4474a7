#include "powderdem/cancellation.hpp"

namespace powderdem {

namespace {

thread_local const std::atomic<bool>* current_flag = nullptr;

}  // namespace

CancellationScope::CancellationScope(const std::atomic<bool>& cancelled) : outer_(current_flag) {
  current_flag = &cancelled;
}

CancellationScope::~CancellationScope() { current_flag = outer_; }

void throw_if_cancelled() {
  if (current_flag != nullptr && current_flag->load(std::memory_order_relaxed)) {
    throw CancelledError();
  }
}

}  // namespace powderdem
