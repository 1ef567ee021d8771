#include "mi/dist/mpi_batch_ranks.h"

#include <algorithm>

#include "mpi_wait.h"

namespace mi::dist {

namespace {

constexpr int kRowsTag = 811;

}  // namespace

MpiBatchRanks::MpiBatchRanks(const CancelToken* cancel) : cancel_(cancel) {
  MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
  MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
  // Every rank allocates one counter (MPI_Win_allocate lets ranks on one node share memory,
  // so that a claim never waits for rank 0 to enter MPI); only rank 0's is used.
  MPI_Win_allocate(MPI_Aint(sizeof(int64_t)), int(sizeof(int64_t)), MPI_INFO_NULL, comm_, &counter_, &window_);
  *counter_ = 0;
  // No rank claims before rank 0's counter is set.
  MPI_Barrier(comm_);
}

MpiBatchRanks::~MpiBatchRanks() {
  // A rank that was interrupted leaves without the collective frees: its peers may be gone.
  if (cancel_ && cancel_->requested()) return;
  MPI_Win_free(&window_);
  MPI_Comm_free(&comm_);
}

Status MpiBatchRanks::agree(const Status& local) { return detail::agree(comm_, local, cancel_); }

Status MpiBatchRanks::claim(size_t& position) {
  MI_RETURN_IF_ERROR(checkCancel(cancel_));
  const int64_t one = 1;
  int64_t taken = 0;
  int code = MPI_Win_lock(MPI_LOCK_SHARED, 0, 0, window_);
  if (code == MPI_SUCCESS) code = MPI_Fetch_and_op(&one, &taken, MPI_INT64_T, 0, 0, MPI_SUM, window_);
  if (code == MPI_SUCCESS) code = MPI_Win_unlock(0, window_);
  if (code != MPI_SUCCESS) return detail::mpiError(code, "claiming the next mesh of the batch");
  position = size_t(taken);
  return Status::ok();
}

Status MpiBatchRanks::gatherRows(std::vector<std::pair<size_t, std::string>>& rows) {
  // Each row travels as its position, its length and its text.
  if (rank_ != 0) {
    std::vector<uint64_t> heads;
    std::string texts;
    for (const auto& [position, text] : rows) {
      heads.push_back(position);
      heads.push_back(text.size());
      texts += text;
    }
    const uint64_t sizes[2] = {uint64_t(rows.size()), uint64_t(texts.size())};
    MI_RETURN_IF_ERROR(detail::sendBytes(comm_, 0, kRowsTag, sizes, sizeof(sizes), cancel_));
    MI_RETURN_IF_ERROR(detail::sendBytes(comm_, 0, kRowsTag, heads.data(), heads.size() * sizeof(uint64_t), cancel_));
    MI_RETURN_IF_ERROR(detail::sendBytes(comm_, 0, kRowsTag, texts.data(), texts.size(), cancel_));
    rows.clear();
    return Status::ok();
  }
  for (int peer = 1; peer < ranks_; ++peer) {
    uint64_t sizes[2] = {0, 0};
    MI_RETURN_IF_ERROR(detail::recvBytes(comm_, peer, kRowsTag, sizes, sizeof(sizes), cancel_));
    std::vector<uint64_t> heads(2 * sizes[0]);
    std::string texts(sizes[1], '\0');
    MI_RETURN_IF_ERROR(
        detail::recvBytes(comm_, peer, kRowsTag, heads.data(), heads.size() * sizeof(uint64_t), cancel_));
    MI_RETURN_IF_ERROR(detail::recvBytes(comm_, peer, kRowsTag, texts.data(), texts.size(), cancel_));
    size_t at = 0;
    for (size_t r = 0; r < size_t(sizes[0]); ++r) {
      const size_t length = size_t(heads[2 * r + 1]);
      if (at + length > texts.size()) return ioError("rank " + std::to_string(peer) + " sent a malformed row");
      rows.emplace_back(size_t(heads[2 * r]), texts.substr(at, length));
      at += length;
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return Status::ok();
}

}  // namespace mi::dist
