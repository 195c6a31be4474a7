#include "core/thread_team.hpp"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <utility>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace powderdem {
namespace {

// How long a member waits for the next call, or the leader for the members, before it sleeps.
// A step's calls come microseconds apart; a server's run may wait between requests for seconds.
// OMP_WAIT_POLICY=passive (for a machine shared with other jobs) sleeps at once, as OpenMP's
// passive threads do; so does a team with more threads than the machine has, where a spinning
// member would keep the one it waits for off its core.
std::chrono::nanoseconds spin_time(std::size_t team_threads) {
  static const bool passive = [] {
    const char* policy = std::getenv("OMP_WAIT_POLICY");
    return policy != nullptr && strcasecmp(policy, "passive") == 0;
  }();
  if (passive || team_threads > std::max(1U, std::thread::hardware_concurrency())) {
    return std::chrono::nanoseconds(0);
  }
  return std::chrono::nanoseconds(200'000);
}

// Tells the core that this is a spin-wait (it yields to a sibling hyperthread and saves power).
inline void pause_in_spin() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// Spins while `busy()` for at most `limit`; returns whether it is still busy.
template <class Busy>
bool spin_while(std::int64_t limit_ns, const Busy& busy) {
  const std::chrono::nanoseconds limit(limit_ns);
  if (limit.count() == 0) return busy();
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    for (int k = 0; k < 64; ++k) {
      if (!busy()) return false;
      pause_in_spin();
    }
    if (std::chrono::steady_clock::now() - start > limit) return busy();
  }
}

thread_local bool serving_a_team = false;

}  // namespace

ThreadTeam* ThreadTeam::of_this_thread() {
  if (serving_a_team) return nullptr;
  thread_local std::unique_ptr<ThreadTeam> team = std::make_unique<ThreadTeam>();
  return team.get();
}

ThreadTeam::~ThreadTeam() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
    dispatch_.generation.fetch_add(1);
  }
  wake_.notify_all();
  for (const std::unique_ptr<Member>& member : members_) member->thread.join();
}

void ThreadTeam::run(int chunks, ChunkCall call, const void* context) {
  if (leading_) {
    for (int chunk = 0; chunk < chunks; ++chunk) call(context, chunk);
    return;
  }
  leading_ = true;
  const std::uint32_t current = dispatch_.generation.load(std::memory_order_relaxed);
  while (static_cast<int>(members_.size()) < chunks - 1) {
    const int index = static_cast<int>(members_.size()) + 1;
    Member& member = *members_.emplace_back(std::make_unique<Member>());
    member.finished.store(current, std::memory_order_relaxed);
    member.thread = std::thread([this, index, current, &member] { serve(index, current, member); });
    spin_ns_.store(spin_time(members_.size() + 1).count(), std::memory_order_relaxed);
  }
  dispatch_.chunks = chunks;
  dispatch_.call = call;
  dispatch_.context = context;
  // seq_cst: ordered before the read of sleepers_ (wake_members).
  const std::uint32_t generation = dispatch_.generation.fetch_add(1) + 1;
  wake_members();
  std::exception_ptr failure;
  try {
    call(context, 0);
  } catch (...) {
    failure = std::current_exception();
  }
  wait_for_members(generation);
  leading_ = false;
  // Read only after a failure: the members' lines stay theirs on every other call.
  if (dispatch_.member_failed.load(std::memory_order_relaxed)) {
    dispatch_.member_failed.store(false, std::memory_order_relaxed);
    for (const std::unique_ptr<Member>& member : members_) {
      std::exception_ptr thrown = std::exchange(member->failure, nullptr);
      if (!failure) failure = std::move(thrown);
    }
  }
  if (failure) std::rethrow_exception(failure);
}

// A member that found no new generation counted itself in sleepers_ before it looked again under
// the mutex; the generation moved on before sleepers_ was read here. So either it sees the new
// generation, or it is counted and woken.
void ThreadTeam::wake_members() {
  if (sleepers_.load() == 0) return;
  { const std::lock_guard lock(mutex_); }
  wake_.notify_all();
}

void ThreadTeam::wait_for_members(std::uint32_t generation) {
  const auto busy = [&] {
    for (const std::unique_ptr<Member>& member : members_) {
      if (member->finished.load(std::memory_order_acquire) != generation) return true;
    }
    return false;
  };
  if (!spin_while(spin_ns_.load(std::memory_order_relaxed), busy)) return;
  std::unique_lock lock(mutex_);
  leader_sleeping_.store(true);
  finished_.wait(lock, [&] { return !busy(); });
  leader_sleeping_.store(false, std::memory_order_relaxed);
}

void ThreadTeam::serve(int index, std::uint32_t seen, Member& member) {
  serving_a_team = true;
  for (;;) {
    const auto idle = [&] { return dispatch_.generation.load(std::memory_order_acquire) == seen; };
    if (spin_while(spin_ns_.load(std::memory_order_relaxed), idle)) {
      sleepers_.fetch_add(1);
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return dispatch_.generation.load() != seen; });
      }
      sleepers_.fetch_sub(1, std::memory_order_relaxed);
    }
    seen = dispatch_.generation.load(std::memory_order_acquire);
    if (stopping_) return;
    if (index < dispatch_.chunks) {
      try {
        dispatch_.call(dispatch_.context, index);
      } catch (...) {
        member.failure = std::current_exception();
        dispatch_.member_failed.store(true, std::memory_order_relaxed);
      }
    }
    // seq_cst: ordered before the read of leader_sleeping_, which the leader set before it
    // looked at the members again under the mutex.
    member.finished.store(seen);
    if (leader_sleeping_.load()) {
      { const std::lock_guard lock(mutex_); }
      finished_.notify_one();
    }
  }
}

}  // namespace powderdem
