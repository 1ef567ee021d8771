// MPI calls the run can leave: every wait polls its requests and returns kCancelled once the
// run's CancelToken is requested, since a blocking MPI call would not return while a peer is
// gone; transfers of any size are cut into messages MPI's int counts can describe.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <span>
#include <string>

#include "mi/cancel.h"
#include "mi/status.h"

namespace mi::dist::detail {

/// Largest message of a transfer: MPI counts are ints, and smaller messages let a cancelled
/// run leave between them.
inline constexpr uint64_t kMaxMessageBytes = uint64_t(1) << 26;

/// Waits until every request is complete (statuses may be null), or fails with kCancelled.
Status waitAll(std::span<MPI_Request> requests, MPI_Status* statuses, const CancelToken* cancel);

/// Sends `bytes` bytes to `peer` as consecutive messages with `tag`; recvBytes receives them
/// (the receiver knows `bytes`). Messages between two ranks arrive in order (MPI's rule).
Status sendBytes(MPI_Comm comm, int peer, int tag, const void* data, uint64_t bytes, const CancelToken* cancel);
Status recvBytes(MPI_Comm comm, int peer, int tag, void* data, uint64_t bytes, const CancelToken* cancel);

/// Whether every rank calling this reached it without failure: ok, or the failure of the
/// lowest failing rank (its code, and its message prefixed "rank N: " when there are several
/// ranks) on every rank. Collective; `local` is this rank's outcome.
Status agree(MPI_Comm comm, const Status& local, const CancelToken* cancel);

/// A failed MPI call as a Status naming what was attempted.
Status mpiError(int code, const std::string& what);

}  // namespace mi::dist::detail
