#include "support/test_env.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

namespace mi::test {

std::optional<std::string> sharedMeshDir() {
  const char* env = std::getenv("MIMESH_MESHES");
  std::string dir = env && *env ? env : MI_DEFAULT_MESH_DIR;
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return dir;
}

std::string fixturePath(const std::string& name) { return std::string(MI_TEST_DATA_DIR) + "/" + name; }

std::string tempDir() {
  static const std::string dir = [] {
    std::string base = std::filesystem::temp_directory_path().string() + "/mimesh-test-" +
                       std::to_string(::getpid());
    std::filesystem::remove_all(base);
    std::filesystem::create_directories(base);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(tempDir(), ec);
    });
    return base;
  }();
  return dir;
}

}  // namespace mi::test
