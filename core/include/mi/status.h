// Error reporting for mimesh: a Status value, never exceptions across I/O or task boundaries.
#pragma once

#include <cassert>
#include <string>
#include <utility>

namespace mi {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,  ///< a bad option or parameter from the user
  kParseError,       ///< a malformed input file; the message names the file and offset/line
  kIoError,          ///< the OS refused a read/write/open
  kNoSpace,          ///< the disk is full
  kCorruption,       ///< a spill file failed its checksum or framing
  kBudgetExceeded,   ///< the RAM budget cannot hold the smallest working set
  kCancelled,        ///< interrupted by the user (SIGINT/SIGTERM)
  kUnsupported,      ///< a valid input this build cannot handle
};

const char* statusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status ok() { return {}; }

  bool isOk() const { return code_ == StatusCode::kOk; }
  explicit operator bool() const { return isOk(); }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  std::string toString() const;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status invalidArgument(std::string m) { return {StatusCode::kInvalidArgument, std::move(m)}; }
inline Status parseError(std::string m) { return {StatusCode::kParseError, std::move(m)}; }
inline Status ioError(std::string m) { return {StatusCode::kIoError, std::move(m)}; }

}  // namespace mi

#define MI_RETURN_IF_ERROR(expr)               \
  do {                                         \
    ::mi::Status mi_status_ = (expr);          \
    if (!mi_status_.isOk()) return mi_status_; \
  } while (0)

// Internal invariants only; never fires on user input. Compiled out unless MI_ENABLE_ASSERT.
#ifdef MI_ENABLE_ASSERT
#define MI_ASSERT(cond) assert(cond)
#else
#define MI_ASSERT(cond) ((void)0)
#endif
