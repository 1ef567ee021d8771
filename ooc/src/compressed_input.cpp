#include "compressed_input.h"

#include <zstd.h>

#include <boost/iostreams/device/array.hpp>
#include <boost/iostreams/filter/gzip.hpp>
#include <boost/iostreams/filtering_streambuf.hpp>
#include <memory>
#include <new>

#include "reader_detail.h"

namespace mi::ooc::detail {
namespace {

bool startsWith(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && s.substr(0, prefix.size()) == prefix;
}

Status gunzip(const std::string& path, std::string_view in, const InflateSink& sink) {
  namespace bio = boost::iostreams;
  std::string chunk(size_t(1) << 16, '\0');
  try {
    bio::filtering_istreambuf stream;
    stream.push(bio::gzip_decompressor());
    stream.push(bio::array_source(in.data(), in.size()));
    for (;;) {
      const std::streamsize n = stream.sgetn(chunk.data(), std::streamsize(chunk.size()));
      if (n <= 0) return Status::ok();
      MI_RETURN_IF_ERROR(sink(std::string_view(chunk.data(), size_t(n))));
    }
  } catch (const std::bad_alloc&) {
    throw;
  } catch (const std::exception& e) {
    return parseError(path + ": byte 0: corrupt or truncated gzip data (" + e.what() + ")");
  }
}

Status unzstd(const std::string& path, std::string_view in, const InflateSink& sink) {
  std::unique_ptr<ZSTD_DCtx, size_t (*)(ZSTD_DCtx*)> dctx(ZSTD_createDCtx(), ZSTD_freeDCtx);
  if (!dctx) throw std::bad_alloc();
  std::string chunk(ZSTD_DStreamOutSize(), '\0');
  ZSTD_inBuffer input{in.data(), in.size(), 0};
  for (;;) {
    ZSTD_outBuffer output{chunk.data(), chunk.size(), 0};
    const size_t pending = ZSTD_decompressStream(dctx.get(), &output, &input);
    if (ZSTD_isError(pending))
      return byteError(path, input.pos, std::string("corrupt zstd data (") + ZSTD_getErrorName(pending) + ")");
    MI_RETURN_IF_ERROR(sink(std::string_view(chunk.data(), output.pos)));
    if (input.pos < input.size) continue;
    if (pending == 0) return Status::ok();
    // All input consumed: the decoder either still holds output or the frame is cut short.
    if (output.pos < output.size) return byteError(path, input.pos, "truncated zstd data");
  }
}

}  // namespace

Compression detectCompression(std::string_view head) {
  if (startsWith(head, "\x1f\x8b")) return Compression::kGzip;
  if (startsWith(head, "\x28\xb5\x2f\xfd")) return Compression::kZstd;
  return Compression::kNone;
}

const char* compressionName(Compression compression) {
  switch (compression) {
    case Compression::kGzip:
      return "gzip";
    case Compression::kZstd:
      return "zstd";
    case Compression::kNone:
      break;
  }
  return "";
}

Status inflate(const std::string& path, std::string_view in, Compression compression, const InflateSink& sink) {
  if (compression == Compression::kGzip) return gunzip(path, in, sink);
  if (compression == Compression::kZstd) return unzstd(path, in, sink);
  return sink(in);
}

}  // namespace mi::ooc::detail
