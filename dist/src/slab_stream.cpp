#include "slab_stream.h"

#include "mpi_wait.h"

namespace mi::dist::detail {

namespace {

constexpr int kSlabTag = 2;

// Sent before each slab: whether it sealed (then its layers and table sizes) or failed (then
// the status code and the length of its message, which follows).
struct SlabHeader {
  int64_t sealed = 0;
  int64_t code = 0, message_bytes = 0;
  int64_t begin = 0, end = 0;
  int64_t offsets[kAxisCount] = {}, values[kAxisCount] = {};
  int64_t stride[kAxisCount] = {}, payload[kAxisCount] = {};
};

template <class T>
Status sendVector(MPI_Comm comm, const std::vector<T>& v, const CancelToken* cancel, uint64_t& bytes) {
  bytes += v.size() * sizeof(T);
  return sendBytes(comm, 0, kSlabTag, v.data(), v.size() * sizeof(T), cancel);
}

template <class T>
Status recvVector(MPI_Comm comm, int from, int64_t count, std::vector<T>& v, const CancelToken* cancel) {
  v.resize(size_t(count));
  return recvBytes(comm, from, kSlabTag, v.data(), v.size() * sizeof(T), cancel);
}

}  // namespace

Status sendOwnedSlabs(MPI_Comm comm, const SlabOwners& owners, SlabSource& source, const CancelToken* cancel,
                      Traffic& traffic) {
  int rank = 0;
  MPI_Comm_rank(comm, &rank);
  for (int s = owners.first(rank); s < owners.first(rank + 1); ++s) {
    SlabTables tables;
    const Status sealed = source.slab(s, tables);
    MI_RETURN_IF_ERROR(checkCancel(cancel));
    SlabHeader header;
    header.sealed = sealed.isOk();
    if (!sealed.isOk()) {
      header.code = int64_t(sealed.code());
      header.message_bytes = int64_t(sealed.message().size());
      MI_RETURN_IF_ERROR(sendBytes(comm, 0, kSlabTag, &header, sizeof header, cancel));
      MI_RETURN_IF_ERROR(sendBytes(comm, 0, kSlabTag, sealed.message().data(), sealed.message().size(), cancel));
      return sealed;
    }
    header.begin = tables.begin;
    header.end = tables.end;
    for (int f = 0; f < kAxisCount; ++f) {
      header.offsets[f] = int64_t(tables.family[f].offsets.size());
      header.values[f] = int64_t(tables.family[f].values.size());
      header.stride[f] = tables.family[f].stride;
      header.payload[f] = int64_t(tables.family[f].payload.size());
    }
    MI_RETURN_IF_ERROR(sendBytes(comm, 0, kSlabTag, &header, sizeof header, cancel));
    traffic.slab_bytes_sent += sizeof header;
    for (const FamilyTable& t : tables.family) {
      MI_RETURN_IF_ERROR(sendVector(comm, t.offsets, cancel, traffic.slab_bytes_sent));
      MI_RETURN_IF_ERROR(sendVector(comm, t.values, cancel, traffic.slab_bytes_sent));
      MI_RETURN_IF_ERROR(sendVector(comm, t.payload, cancel, traffic.slab_bytes_sent));
    }
    ++traffic.messages;
  }
  return Status::ok();
}

Status RankedSlabSource::receive(int slab, SlabTables& out) {
  const int from = owners_.ownerOf(slab);
  SlabHeader header;
  MI_RETURN_IF_ERROR(recvBytes(comm_, from, kSlabTag, &header, sizeof header, cancel_));
  if (!header.sealed) {
    failed_[size_t(from)] = 1;
    std::string message(size_t(header.message_bytes), '\0');
    MI_RETURN_IF_ERROR(recvBytes(comm_, from, kSlabTag, message.data(), message.size(), cancel_));
    return {StatusCode(header.code), "rank " + std::to_string(from) + ": " + message};
  }
  out.begin = int32_t(header.begin);
  out.end = int32_t(header.end);
  for (int f = 0; f < kAxisCount; ++f) {
    MI_RETURN_IF_ERROR(recvVector(comm_, from, header.offsets[f], out.family[f].offsets, cancel_));
    MI_RETURN_IF_ERROR(recvVector(comm_, from, header.values[f], out.family[f].values, cancel_));
    out.family[f].stride = uint32_t(header.stride[f]);
    MI_RETURN_IF_ERROR(recvVector(comm_, from, header.payload[f], out.family[f].payload, cancel_));
  }
  return Status::ok();
}

Status RankedSlabSource::slab(int slab, SlabTables& out) {
  next_ = slab + 1;
  if (owners_.ownerOf(slab) == 0) return own_.slab(slab, out);
  return receive(slab, out);
}

Status RankedSlabSource::drain() {
  for (int s = next_; s < owners_.slabCount(); ++s) {
    const int from = owners_.ownerOf(s);
    if (from == 0 || failed_[size_t(from)]) continue;
    SlabTables dropped;
    const Status status = receive(s, dropped);
    if (status.code() == StatusCode::kCancelled) return status;
  }
  next_ = owners_.slabCount();
  return Status::ok();
}

}  // namespace mi::dist::detail
