#include "mpi_wait.h"

#include <algorithm>
#include <chrono>
#include <climits>
#include <thread>
#include <vector>

namespace mi::dist::detail {

namespace {

// Pauses between polls grow to this: a waiting rank then takes next to no CPU from the ranks
// that work (the tests oversubscribe two cores), and a message waits at most this long.
constexpr auto kMaxPause = std::chrono::microseconds(500);

}  // namespace

Status mpiError(int code, const std::string& what) {
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(code, text, &length);
  return ioError(what + " failed: " + std::string(text, size_t(length)));
}

Status waitAll(std::span<MPI_Request> requests, MPI_Status* statuses, const CancelToken* cancel) {
  auto pause = std::chrono::microseconds(1);
  for (;;) {
    int done = 0;
    const int code =
        MPI_Testall(int(requests.size()), requests.data(), &done, statuses ? statuses : MPI_STATUSES_IGNORE);
    if (code != MPI_SUCCESS) return mpiError(code, "MPI_Testall");
    if (done) return Status::ok();
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, kMaxPause);
  }
}

Status sendBytes(MPI_Comm comm, int peer, int tag, const void* data, uint64_t bytes, const CancelToken* cancel) {
  const char* p = static_cast<const char*>(data);
  do {
    const uint64_t n = std::min(bytes, kMaxMessageBytes);
    MPI_Request request;
    const int code = MPI_Isend(p, int(n), MPI_BYTE, peer, tag, comm, &request);
    if (code != MPI_SUCCESS) return mpiError(code, "MPI_Isend to rank " + std::to_string(peer));
    MI_RETURN_IF_ERROR(waitAll({&request, 1}, nullptr, cancel));
    p += n;
    bytes -= n;
  } while (bytes > 0);
  return Status::ok();
}

Status recvBytes(MPI_Comm comm, int peer, int tag, void* data, uint64_t bytes, const CancelToken* cancel) {
  char* p = static_cast<char*>(data);
  do {
    const uint64_t n = std::min(bytes, kMaxMessageBytes);
    MPI_Request request;
    const int code = MPI_Irecv(p, int(n), MPI_BYTE, peer, tag, comm, &request);
    if (code != MPI_SUCCESS) return mpiError(code, "MPI_Irecv from rank " + std::to_string(peer));
    MI_RETURN_IF_ERROR(waitAll({&request, 1}, nullptr, cancel));
    p += n;
    bytes -= n;
  } while (bytes > 0);
  return Status::ok();
}

Status agree(MPI_Comm comm, const Status& local, const CancelToken* cancel) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  int mine = local.isOk() ? INT_MAX : rank, lowest = INT_MAX;
  MPI_Request request;
  MPI_Iallreduce(&mine, &lowest, 1, MPI_INT, MPI_MIN, comm, &request);
  MI_RETURN_IF_ERROR(waitAll({&request, 1}, nullptr, cancel));
  if (lowest == INT_MAX) return Status::ok();
  // The failing rank's code and message, to every rank.
  int64_t header[2] = {int64_t(local.code()), int64_t(local.message().size())};
  MPI_Ibcast(header, 2, MPI_INT64_T, lowest, comm, &request);
  MI_RETURN_IF_ERROR(waitAll({&request, 1}, nullptr, cancel));
  std::string message = rank == lowest ? local.message() : std::string(size_t(header[1]), '\0');
  MPI_Ibcast(message.data(), int(message.size()), MPI_CHAR, lowest, comm, &request);
  MI_RETURN_IF_ERROR(waitAll({&request, 1}, nullptr, cancel));
  if (ranks > 1) message = "rank " + std::to_string(lowest) + ": " + message;
  return {StatusCode(header[0]), message};
}

}  // namespace mi::dist::detail
