#include "mi/dist/mpi_slab_ranks.h"

#include <sys/resource.h>

#include <chrono>
#include <climits>
#include <type_traits>

#include "mi/elapsed.h"
#include "mi/mesh_slab_source.h"
#include "mi/progress_view.h"
#include "mpi_wait.h"
#include "record_exchange.h"
#include "slab_stream.h"

namespace mi::dist {

namespace {

// Open MPI's own buffers that grow after MPI_Init (which the process part of the budget
// already measured): the shared-memory transport's fragments and the eager sends to each peer.
constexpr uint64_t kMpiTransportBytes = uint64_t(8) << 20;

uint64_t peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return uint64_t(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

}  // namespace

MpiSlabRanks::MpiSlabRanks(const CancelToken* cancel) : cancel_(cancel) {
  MPI_Comm_dup(MPI_COMM_WORLD, &comm_);
  MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &ranks_);
}

MpiSlabRanks::~MpiSlabRanks() {
  // A rank that leaves mid-way (cancelled) may have requests pending on the communicator.
  if (!failure_ || failure_->code() != StatusCode::kCancelled) MPI_Comm_free(&comm_);
}

Status MpiSlabRanks::agreeOn(const Status& local) {
  if (failure_) return *failure_;
  Status agreed = detail::agree(comm_, local, cancel_);
  if (!agreed.isOk()) failure_ = agreed;
  return agreed;
}

Status MpiSlabRanks::finish(const Status& local) {
  if (local.code() == StatusCode::kCancelled) {
    failure_ = local;
    return local;
  }
  // A failure agreed on earlier comes back through the run, decorated with the input's name.
  if (failure_) return local.isOk() ? *failure_ : local;
  return agreeOn(local);
}

Status MpiSlabRanks::reduceBounds(Aabb& bounds) {
  MI_RETURN_IF_ERROR(agreeOn(Status::ok()));
  double low[3] = {bounds.min.x, bounds.min.y, bounds.min.z}, high[3] = {bounds.max.x, bounds.max.y, bounds.max.z};
  MPI_Request requests[2];
  MPI_Iallreduce(MPI_IN_PLACE, low, 3, MPI_DOUBLE, MPI_MIN, comm_, &requests[0]);
  MPI_Iallreduce(MPI_IN_PLACE, high, 3, MPI_DOUBLE, MPI_MAX, comm_, &requests[1]);
  MI_RETURN_IF_ERROR(detail::waitAll(requests, nullptr, cancel_));
  bounds.min = {low[0], low[1], low[2]};
  bounds.max = {high[0], high[1], high[2]};
  return Status::ok();
}

Status MpiSlabRanks::reduceLoad(ooc::LayerLoad& load) {
  MI_RETURN_IF_ERROR(agreeOn(Status::ok()));
  std::vector<double> sums(load.z_edges);
  sums.insert(sums.end(), load.xy_plane.begin(), load.xy_plane.end());
  sums.push_back(load.total);
  sums.push_back(double(load.sampled_faces));
  MPI_Request request;
  MPI_Iallreduce(MPI_IN_PLACE, sums.data(), int(sums.size()), MPI_DOUBLE, MPI_SUM, comm_, &request);
  MI_RETURN_IF_ERROR(detail::waitAll({&request, 1}, nullptr, cancel_));
  const size_t nz = load.z_edges.size();
  std::copy(sums.begin(), sums.begin() + ptrdiff_t(nz), load.z_edges.begin());
  std::copy(sums.begin() + ptrdiff_t(nz), sums.end() - 2, load.xy_plane.begin());
  load.total = sums[sums.size() - 2];
  load.sampled_faces = uint64_t(sums.back());
  return Status::ok();
}

Status MpiSlabRanks::agreePlan(const GridSpec& grid, SlabPlan& plan) {
  MI_RETURN_IF_ERROR(agreeOn(Status::ok()));
  int count = plan.slabCount();
  MPI_Request request;
  MPI_Ibcast(&count, 1, MPI_INT, 0, comm_, &request);
  MI_RETURN_IF_ERROR(detail::waitAll({&request, 1}, nullptr, cancel_));
  plan = SlabPlan(grid, count);
  return Status::ok();
}

uint64_t MpiSlabRanks::messageBytes(uint32_t attribute_bytes) const {
  return detail::exchangeBufferBytes(attribute_bytes) + kMpiTransportBytes;
}

Status MpiSlabRanks::resample(const MeshView& faces, const GridSpec& grid, const SlabPlan& plan,
                              ooc::SpillSlabStore& store, MeshSink& sink, ResampleStats& stats, InsideRule inside,
                              const CancelToken* cancel, RunProgress* progress) {
  const detail::SlabOwners owners(plan.slabCount(), ranks_);
  const size_t z_lines = size_t(grid.nodes[0]) * size_t(grid.nodes[1]);
  if (z_lines > size_t(INT_MAX)) return {StatusCode::kUnsupported, "a grid of more than 2^31 Z lines across ranks"};
  RankFigures mine;
  mine.rank = rank_;
  mine.faces = faces.triangleCount();
  mine.first_slab = owners.first(rank_);
  mine.end_slab = owners.first(rank_ + 1);
  stats.grid = grid;
  stats.slabs = plan.slabCount();
  stats.inside = inside;

  // Discretize this rank's faces into its store, every slab.
  detail::OwnedWindingStore owned(store, mine.first_slab, mine.end_slab, z_lines);
  const ProgressMeshView counted(faces, progress);
  MeshSlabSource source(counted, grid, plan, owned, inside, cancel);
  auto start = std::chrono::steady_clock::now();
  beginStage(progress, RunStage::kDiscretize, faces.triangleCount());
  MI_RETURN_IF_ERROR(agreeOn(source.discretize()));
  mine.discretize_seconds = secondsSince(start);

  // Route the records to the owners of their slabs.
  start = std::chrono::steady_clock::now();
  detail::Traffic traffic;
  const Status exchanged =
      detail::exchangeRecords(comm_, owners, owned, faces.attributeLayout().stride(), cancel, traffic);
  if (exchanged.code() == StatusCode::kCancelled) return exchanged;
  MI_RETURN_IF_ERROR(agreeOn(exchanged));

  // The Z lines cross every slab: their whole-line windings, and what each rank's first slab
  // inherits from the slabs of the ranks before it.
  std::vector<int32_t> total(z_lines), carried(z_lines, 0);
  MPI_Request requests[2];
  MPI_Iallreduce(owned.zSums().data(), total.data(), int(z_lines), MPI_INT32_T, MPI_SUM, comm_, &requests[0]);
  MPI_Iexscan(owned.zSums().data(), carried.data(), int(z_lines), MPI_INT32_T, MPI_SUM, comm_, &requests[1]);
  MI_RETURN_IF_ERROR(detail::waitAll(requests, nullptr, cancel));
  if (rank_ == 0) std::fill(carried.begin(), carried.end(), 0);  // MPI_Exscan leaves rank 0's undefined
  owned.zSums() = {};
  source.setZLineWindings(std::move(total), std::move(carried));
  mine.exchange_seconds = secondsSince(start);

  // Seal on the owners, reconstruct on rank 0 in slab order.
  start = std::chrono::steady_clock::now();
  Status local;
  if (rank_ == 0) {
    detail::RankedSlabSource ranked(comm_, owners, source, cancel);
    local = reconstructSlabs(ranked, grid, plan, sink, stats.reconstruct, stats.seconds, cancel, progress);
    if (!local.isOk() && local.code() != StatusCode::kCancelled) {
      const Status drained = ranked.drain();
      if (drained.code() == StatusCode::kCancelled) return drained;
    }
  } else {
    local = detail::sendOwnedSlabs(comm_, owners, source, cancel, traffic);
  }
  if (local.code() == StatusCode::kCancelled) return local;
  MI_RETURN_IF_ERROR(agreeOn(local));
  mine.seal_send_seconds = secondsSince(start);
  stats.seconds.discretize = mine.discretize_seconds;

  // The figures of the whole run, on rank 0.
  uint64_t counts[3] = {faces.triangleCount(), source.interceptsFound(), source.interceptsKept()};
  uint64_t sums[3] = {};
  mine.records_sent = traffic.records_sent;
  mine.record_bytes_sent = traffic.record_bytes_sent;
  mine.slab_bytes_sent = traffic.slab_bytes_sent;
  mine.messages = traffic.messages;
  mine.records_spilled = store.stats().records_spilled;
  mine.peak_rss_bytes = peakRssBytes();
  static_assert(std::is_trivially_copyable_v<RankFigures>);
  if (rank_ == 0) figures_.resize(size_t(ranks_));
  MPI_Ireduce(counts, sums, 3, MPI_UINT64_T, MPI_SUM, 0, comm_, &requests[0]);
  MPI_Igather(&mine, int(sizeof mine), MPI_BYTE, figures_.data(), int(sizeof mine), MPI_BYTE, 0, comm_, &requests[1]);
  MI_RETURN_IF_ERROR(detail::waitAll(requests, nullptr, cancel));
  stats.input_triangles = sums[0];
  stats.intercepts_found = sums[1];
  stats.intercepts_kept = sums[2];
  return Status::ok();
}

}  // namespace mi::dist
