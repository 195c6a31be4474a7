#pragma once
// A run worker's inbox: requests posted by the router thread, and at most one stop order. The
// worker takes everything waiting in one go, between steps, and closes the box when it retires,
// so that no request can slip in unanswered.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "powderdem/v1/service.pb.h"
#include "protocol/envelope.hpp"

namespace powderdem::server {

struct Letter {
  RequestContext context;
  v1::Request request;
};

inline constexpr const char* kShutdownReason = "the server is shutting down";

struct StopOrder {
  std::string reason;                     // told to a Step still waiting for its target
  std::optional<RequestContext> request;  // the DeleteRun to answer once stopped
};

struct MailboxContents {
  std::vector<Letter> letters;
  std::optional<StopOrder> stop;
};

// What a run lets wait for it by default (a run that is being created, or busy in a long step,
// takes its letters late), so that a client sending faster than the run answers cannot fill the
// memory.
inline constexpr std::size_t kMaxWaitingLetters = 1024;
inline constexpr std::size_t kMaxWaitingBytes = std::size_t{256} << 20;

enum class PostResult { kPosted, kClosed, kFull };

class Mailbox {
 public:
  explicit Mailbox(std::size_t max_letters = kMaxWaitingLetters,
                   std::size_t max_bytes = kMaxWaitingBytes)
      : max_letters_(max_letters), max_bytes_(max_bytes) {}

  // kClosed once the box is closed, kFull while max_letters or max_bytes (serialized requests)
  // are waiting; the letter is dropped then.
  PostResult post(Letter letter) {
    const std::size_t bytes = letter.request.ByteSizeLong();
    {
      const std::lock_guard lock(mutex_);
      if (closed_) return PostResult::kClosed;
      if (letters_.size() >= max_letters_ || waiting_bytes_ + bytes > max_bytes_) {
        return PostResult::kFull;
      }
      waiting_bytes_ += bytes;
      letters_.push_back(std::move(letter));
    }
    wake_.notify_one();
    return PostResult::kPosted;
  }

  // The first order wins; later ones only repeat it. False (the order is dropped) once the box
  // is closed: the worker has retired and will not answer the order's request.
  bool order_stop(StopOrder order) {
    {
      const std::lock_guard lock(mutex_);
      if (closed_) return false;
      if (!stop_) stop_ = std::move(order);
    }
    wake_.notify_one();
    return true;
  }

  // Everything waiting, after blocking until something is there or `until` passes (nullopt:
  // no limit; a time in the past: do not block).
  MailboxContents take(std::optional<std::chrono::steady_clock::time_point> until) {
    std::unique_lock lock(mutex_);
    auto ready = [&] { return !letters_.empty() || stop_.has_value(); };
    if (until) {
      wake_.wait_until(lock, *until, ready);
    } else {
      wake_.wait(lock, ready);
    }
    MailboxContents contents{
        {std::make_move_iterator(letters_.begin()), std::make_move_iterator(letters_.end())},
        stop_};
    letters_.clear();
    waiting_bytes_ = 0;
    return contents;
  }

  // Refuses every later letter and stop order; returns the letters still waiting and the stop
  // order, if one came, so that the closing worker answers every request it was given.
  MailboxContents close() {
    const std::lock_guard lock(mutex_);
    closed_ = true;
    MailboxContents left{
        {std::make_move_iterator(letters_.begin()), std::make_move_iterator(letters_.end())},
        stop_};
    letters_.clear();
    waiting_bytes_ = 0;
    return left;
  }

  bool closed() const {
    const std::lock_guard lock(mutex_);
    return closed_;
  }

 private:
  const std::size_t max_letters_;
  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Letter> letters_;
  std::size_t waiting_bytes_ = 0;
  std::optional<StopOrder> stop_;
  bool closed_ = false;
};

}  // namespace powderdem::server
