// gzip and zstd inputs: recognised by their magic bytes and decompressed a chunk at a time into
// a sink, so the caller decides where the bytes go (a string for readMesh, a file on the spill
// disk for a run under --max-ram).
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include "mi/status.h"

namespace mi::ooc::detail {

enum class Compression { kNone, kGzip, kZstd };

/// The compression of a file starting with `head` (its first 4 bytes suffice).
Compression detectCompression(std::string_view head);
/// "gzip", "zstd" or "" (ReadReport::compression).
const char* compressionName(Compression compression);

/// Receives each decompressed chunk in order; an error stops the decompression and is returned.
using InflateSink = std::function<Status(std::string_view chunk)>;

/// Decompresses `in`, the whole content of the file `path` (named in messages), into `sink`.
/// Corrupt or truncated data: kParseError naming the file and, for zstd, the byte offset.
Status inflate(const std::string& path, std::string_view in, Compression compression, const InflateSink& sink);

}  // namespace mi::ooc::detail
