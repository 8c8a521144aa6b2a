#pragma once

// The lifetime link between a server stream (JobStream, RemoteJobStream) and the callbacks that
// feed it from other threads (a job's listener, a job store's watcher): gRPC owns the stream
// until OnDone, a callback in progress holds it too, and whichever of the two ends last deletes
// it.

#include <functional>
#include <memory>
#include <mutex>

namespace pto::server {

template <typename Stream>
class StreamLink {
 public:
  explicit StreamLink(Stream* stream) : stream_(stream) {}

  /// For a callback: runs `body` on the stream unless gRPC is done with it; deletes the stream
  /// when gRPC finished meanwhile and this was the last callback.
  void call(const std::function<void(Stream&)>& body) {
    Stream* stream = nullptr;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      if (stream_ == nullptr) return;
      stream = stream_;
      ++active_;
    }
    body(*stream);
    bool last = false;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      --active_;
      last = done_ && active_ == 0;
    }
    if (last) delete stream;
  }

  /// For OnDone: no more callbacks reach the stream; true when none is in progress (then the
  /// caller deletes it, else the last callback does).
  [[nodiscard]] bool close() {
    const std::lock_guard<std::mutex> lock(mutex_);
    stream_ = nullptr;
    done_ = true;
    return active_ == 0;
  }

 private:
  std::mutex mutex_;
  Stream* stream_;
  int active_ = 0;  ///< callbacks in progress
  bool done_ = false;
};

}  // namespace pto::server
