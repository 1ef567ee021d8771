#include "record_exchange.h"

#include <algorithm>
#include <cstring>

#include "mpi_wait.h"

namespace mi::dist::detail {

namespace {

constexpr int kExchangeTag = 1;

// Each message: this header, then `count` records of one (slab, family), then their payloads.
struct ChunkHeader {
  uint32_t slab;
  uint32_t family;
  uint32_t count;
  uint32_t last;  ///< the sender's stream to this rank ends with this message
};
static_assert(sizeof(ChunkHeader) == 16 && sizeof(LineRecord) == 16);

size_t messageBytes(uint32_t stride) { return sizeof(ChunkHeader) + kExchangeRecords * (sizeof(LineRecord) + stride); }

// The records this rank sends to one owner, (slab, family) after (slab, family), each taken
// from the store only when the previous one is sent.
class Outgoing {
 public:
  Outgoing(SlabStore& store, int first_slab, int end_slab, uint32_t stride)
      : store_(store), stride_(stride), next_(first_slab * kAxisCount), end_(end_slab * kAxisCount) {
    advance();
  }

  // Fills `message` with the next chunk; the header says whether it is the last.
  void next(std::vector<unsigned char>& message) {
    ChunkHeader header{uint32_t(route_ / kAxisCount), uint32_t(route_ % kAxisCount), 0, 0};
    header.count = uint32_t(std::min<size_t>(kExchangeRecords, batch_.size() - at_));
    const size_t record_bytes = header.count * sizeof(LineRecord), payload_bytes = size_t(header.count) * stride_;
    message.resize(sizeof header + record_bytes + payload_bytes);
    if (record_bytes)  // an empty chunk (nothing for this owner) has no records to copy from
      std::memcpy(message.data() + sizeof header, batch_.records.data() + at_, record_bytes);
    if (payload_bytes)
      std::memcpy(message.data() + sizeof header + record_bytes, batch_.payload.data() + at_ * stride_, payload_bytes);
    at_ += header.count;
    advance();
    header.last = at_ == batch_.size() ? 1 : 0;
    std::memcpy(message.data(), &header, sizeof header);
  }

  const Status& status() const { return status_; }

 private:
  // Takes (slab, family) pairs until one has records left to send, or none is left.
  void advance() {
    while (at_ == batch_.size() && next_ < end_ && status_.isOk()) {
      batch_ = RecordBatch();
      at_ = 0;
      route_ = next_++;
      status_ = store_.take(route_ / kAxisCount, Axis(route_ % kAxisCount), batch_);
    }
    if (!status_.isOk()) {
      batch_ = RecordBatch();
      at_ = 0;
    }
  }

  SlabStore& store_;
  const uint32_t stride_;
  int next_, end_;
  int route_ = 0;
  RecordBatch batch_;
  size_t at_ = 0;
  Status status_;
};

}  // namespace

uint64_t exchangeBufferBytes(uint32_t stride) { return 2 * messageBytes(stride); }

Status OwnedWindingStore::append(int slab, Axis family, RecordBatch& records) {
  if (family == Axis::kZ && slab >= first_ && slab < end_) {
    std::lock_guard lock(mutex_);
    for (const LineRecord& r : records.records) z_sums_[r.line] += isEntering(r.intercept) ? 1 : -1;
  }
  return inner_.append(slab, family, records);
}

Status exchangeRecords(MPI_Comm comm, const SlabOwners& owners, SlabStore& store, uint32_t stride,
                       const CancelToken* cancel, Traffic& traffic) {
  int rank = 0, ranks = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &ranks);
  Status local;
  std::vector<unsigned char> sending, receiving(messageBytes(stride));
  RecordBatch received;
  for (int round = 1; round < ranks; ++round) {
    const int to = (rank + round) % ranks, from = (rank - round + ranks) % ranks;
    Outgoing outgoing(store, owners.first(to), owners.first(to + 1), stride);
    bool sent_all = false, received_all = false;
    while (!sent_all || !received_all) {
      MPI_Request requests[2];
      MPI_Status statuses[2];
      int n = 0;
      if (!received_all)
        MPI_Irecv(receiving.data(), int(receiving.size()), MPI_BYTE, from, kExchangeTag, comm, &requests[n++]);
      ChunkHeader header{};
      if (!sent_all) {
        outgoing.next(sending);
        std::memcpy(&header, sending.data(), sizeof header);
        MPI_Isend(sending.data(), int(sending.size()), MPI_BYTE, to, kExchangeTag, comm, &requests[n++]);
        traffic.records_sent += header.count;
        traffic.record_bytes_sent += sending.size();
        ++traffic.messages;
      }
      MI_RETURN_IF_ERROR(waitAll({requests, size_t(n)}, statuses, cancel));
      if (!received_all) {
        int bytes = 0;
        MPI_Get_count(&statuses[0], MPI_BYTE, &bytes);
        ChunkHeader in;
        if (size_t(bytes) < sizeof in)
          return ioError("rank " + std::to_string(from) + " sent a truncated record message");
        std::memcpy(&in, receiving.data(), sizeof in);
        const size_t record_bytes = in.count * sizeof(LineRecord), payload_bytes = size_t(in.count) * stride;
        if (in.count > kExchangeRecords || size_t(bytes) != sizeof in + record_bytes + payload_bytes ||
            (in.count > 0 &&
             (int(in.slab) >= owners.slabCount() || owners.ownerOf(int(in.slab)) != rank || in.family >= kAxisCount)))
          return ioError("rank " + std::to_string(from) + " sent a malformed record message");
        if (local.isOk() && in.count > 0) {
          received.records.resize(in.count);
          received.payload.resize(payload_bytes);
          std::memcpy(received.records.data(), receiving.data() + sizeof in, record_bytes);
          if (payload_bytes)
            std::memcpy(received.payload.data(), receiving.data() + sizeof in + record_bytes, payload_bytes);
          local = store.append(int(in.slab), Axis(in.family), received);
        }
        received_all = in.last != 0;
      }
      if (!sent_all) sent_all = header.last != 0;
    }
    if (local.isOk()) local = outgoing.status();
  }
  return local;
}

}  // namespace mi::dist::detail
