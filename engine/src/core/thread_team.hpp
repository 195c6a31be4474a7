#pragma once
// The threads that run the engine's parallel loops: each calling thread (the CLI's, or each run's
// in the server) has a team of its own, which it leads. A call hands chunk c of a loop to member
// c, runs chunk 0 itself and returns when all are done. Between calls the members spin for a
// while, then sleep: a step calls several times, microseconds apart. On two threads of the
// 2-core VM the benchmarks ran on, an OpenMP parallel region costs 2.8 us to start and join, a
// call of this team 0.8 us (docs/benchmarks.md, "Fifth pass"), and a falling 5,000-sphere bed
// makes three such calls in each 75 us step. The thread count still comes from OpenMP
// (powderdem/parallel.hpp): OMP_NUM_THREADS, else every core.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

namespace powderdem {

class ThreadTeam {
 public:
  using ChunkCall = void (*)(const void* context, int chunk);

  // The calling thread's team; null on a member. A loop inside a loop runs serially, on a member
  // and on the leader alike, as OpenMP runs nested regions by default.
  static ThreadTeam* of_this_thread();

  ThreadTeam() = default;
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;
  ~ThreadTeam();

  // call(context, c) for c in [0, chunks), chunk 0 on the calling thread. Where calls throw,
  // every chunk still ends before run() rethrows the exception of the first chunk that threw
  // (an allocation that fails in a member must not end the process, the server's included).
  void run(int chunks, ChunkCall call, const void* context);

 private:
  struct Member;
  void serve(int index, std::uint32_t seen, Member& member);
  void wake_members();
  void wait_for_members(std::uint32_t generation);

  // What the members read once the generation moves on: one cache line, so that a call moves
  // one line to each member and, when it is done, one line of the member's back.
  struct alignas(64) Dispatch {
    std::atomic<std::uint32_t> generation{0};
    int chunks = 0;
    ChunkCall call = nullptr;
    const void* context = nullptr;
    std::atomic<bool> member_failed{false};  // a member's chunk threw (Member::failure)
  };
  struct alignas(64) Member {
    std::atomic<std::uint32_t> finished;  // the last generation this member finished
    std::exception_ptr failure;           // what its chunk threw, written before `finished`
    std::thread thread;
  };

  Dispatch dispatch_;
  std::vector<std::unique_ptr<Member>> members_;  // chunk c runs on members_[c - 1]
  std::atomic<int> sleepers_{0};
  std::atomic<std::int64_t> spin_ns_{0};  // how long to spin before sleeping (spin_time)
  std::atomic<bool> leader_sleeping_{false};
  bool leading_ = false;   // in run(): a call from inside a chunk runs serially
  bool stopping_ = false;  // read by the members under mutex_, or after a generation
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable finished_;
};

}  // namespace powderdem
