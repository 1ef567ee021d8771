// Where tests find their inputs.
#pragma once

#include <optional>
#include <string>

namespace mi::test {

/// The folder of third-party meshes: $MIMESH_MESHES, else ../shared/data/meshes beside the
/// repository; nullopt when it does not exist (tests then GTEST_SKIP).
std::optional<std::string> sharedMeshDir();

/// Path of a small fixture committed under tests/data.
std::string fixturePath(const std::string& name);

/// A fresh, empty temporary directory for this test process.
std::string tempDir();

}  // namespace mi::test

#define MI_REQUIRE_SHARED_MESH(var, name)                                        \
  const auto var##_dir = ::mi::test::sharedMeshDir();                            \
  if (!var##_dir) GTEST_SKIP() << "shared meshes folder not found (MIMESH_MESHES)"; \
  const std::string var = *var##_dir + "/" + (name)
