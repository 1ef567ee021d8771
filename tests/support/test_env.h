// Where tests find their inputs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace mi::test {

/// The folder of third-party meshes: $MIMESH_MESHES, else ../shared/data/meshes beside the
/// repository; nullopt when it does not exist (tests then GTEST_SKIP).
std::optional<std::string> sharedMeshDir();

/// Path of a small fixture committed under tests/data.
std::string fixturePath(const std::string& name);

/// A fresh, empty temporary directory for this test process, removed when it exits.
std::string tempDir();
/// tempDir()/name, emptied and created anew.
std::string freshTempDir(const std::string& name);
/// Entries directly inside `dir` (files and folders).
size_t entryCount(const std::string& dir);

}  // namespace mi::test

// Tests of absolute memory figures (peak RSS against --max-ram) cannot hold under
// AddressSanitizer, whose shadow memory alone exceeds the small budgets they use.
#if defined(__SANITIZE_ADDRESS__)
#define MI_SKIP_UNDER_SANITIZER() GTEST_SKIP() << "peak RSS figures do not apply under AddressSanitizer"
#else
#define MI_SKIP_UNDER_SANITIZER() static_cast<void>(0)
#endif

namespace mi::test {
// Extra budget for tests about behaviour under --max-ram (spilling, cancellation), not about
// its figures: under AddressSanitizer the process alone takes tens of MiB more.
// CPU-time bounds stretch by kSanitizerSlowdown, about what the instrumentation costs.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr uint64_t kSanitizerBudgetMiB = 64;
inline constexpr double kSanitizerSlowdown = 3;
#else
inline constexpr uint64_t kSanitizerBudgetMiB = 0;
inline constexpr double kSanitizerSlowdown = 1;
#endif
}  // namespace mi::test

#define MI_REQUIRE_SHARED_MESH(var, name)                                           \
  const auto var##_dir = ::mi::test::sharedMeshDir();                               \
  if (!var##_dir) GTEST_SKIP() << "shared meshes folder not found (MIMESH_MESHES)"; \
  const std::string var = *var##_dir + "/" + (name)
