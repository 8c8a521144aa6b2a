#pragma once

// WatchJob of a job that another replica runs (postgres_job_store.h): a ServerWriteReactor fed
// with the job's row each time its owner writes it. The same messages as JobStream's, from the
// row: the job's state first (again when it leaves the queue), then every newer best tree the
// owner stored, progress at most once per progress_interval, and the final message. Like
// JobStream it keeps one write in flight and sends only the newest. When this replica stops, the
// stream ends UNAVAILABLE (WatchJob again on another replica).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>

#include <grpcpp/grpcpp.h>

#include "pto/server/postgres_job_store.h"
#include "pto/server/stream_link.h"
#include "pto/v1/planner_service.pb.h"

namespace pto::server {

class Metrics;

class RemoteJobStream final : public grpc::ServerWriteReactor<grpc::ByteBuffer> {
 public:
  struct Options {
    std::chrono::milliseconds progress_interval{250};
    Metrics* metrics = nullptr;                ///< optional
    std::atomic<int>* open_streams = nullptr;  ///< optional: counts streams until OnDone
  };

  /// Starts with `first` (the row as read for the call) and watches the job in `store`.
  RemoteJobStream(PostgresJobStore& store, StoredJob first, Options options);
  RemoteJobStream(const RemoteJobStream&) = delete;
  RemoteJobStream& operator=(const RemoteJobStream&) = delete;

  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  friend class StreamLink<RemoteJobStream>;  // deletes the stream
  ~RemoteJobStream() override = default;
  void pump();
  /// The watcher's call: keeps the newer of `row` and the latest, then pumps.
  void update(std::shared_ptr<const StoredJob> row);
  /// Finishes with `status` (mutex_ held by `lock`, released here).
  void finish(std::unique_lock<std::mutex>& lock, const grpc::Status& status);
  /// Fills message_ from `row`; false when nothing is owed now.
  bool nextMessage(const StoredJob& row);

  PostgresJobStore& store_;
  const std::string id_;
  const Options options_;
  const std::shared_ptr<StreamLink<RemoteJobStream>> link_;
  int watch_ = -1;

  std::mutex mutex_;
  std::shared_ptr<const StoredJob> latest_;  // guarded; null once the store has stopped
  bool in_flight_ = false;
  bool finishing_ = false;
  bool cancelled_ = false;
  bool final_sent_ = false;
  bool state_sent_ = false;
  bool running_sent_ = false;
  std::uint64_t sent_improvements_ = 0;
  std::uint64_t sent_sequence_ = 0;
  std::chrono::steady_clock::time_point last_progress_{};
  pto::v1::PlanUpdate message_;
  grpc::ByteBuffer wire_;
};

}  // namespace pto::server
