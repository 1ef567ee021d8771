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
    std::string base = std::filesystem::temp_directory_path().string() + "/mimesh-test-" + std::to_string(::getpid());
    std::filesystem::remove_all(base);
    std::filesystem::create_directories(base);
    // The handler runs after `dir` is destroyed (it is registered while `dir` is built), so
    // it keeps its own copy of the path, alive until the process ends.
    static const std::string* const doomed = new std::string(base);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(*doomed, ec);
    });
    return base;
  }();
  return dir;
}

std::string freshTempDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::path(tempDir()) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

size_t entryCount(const std::string& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

}  // namespace mi::test
