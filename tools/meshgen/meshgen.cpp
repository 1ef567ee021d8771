// meshgen: writes huge scan-like triangle meshes as binary PLY (or STL) in bounded memory.
//
// The surface is a closed, genus-0 "organic" blob: a sphere in (theta, phi) parameters with a
// radius modulated by a few harmonics, tessellated as rings of quads. Every vertex and face is
// computed from its index, so memory does not grow with the face count; shuffled order uses a
// Feistel permutation of the face indices. Defects are patches in parameter space: holes (faces
// left out), flipped patches (reversed winding), overlapping sheets (a patch repeated slightly
// outside the surface with its own vertices), and deterministic noise on the radius.
//
// --statue writes the surface as a range scanner's archive would: a bumpier radius (ridges and
// dents at a few scales), per-vertex uchar red/green/blue colours, and the vertex lattice cut into
// square patches taken in a shuffled order, each listing its vertices and then its faces row by
// row. Consecutive faces then reference nearby vertices, except the faces on a patch's border,
// which reach into a neighbouring patch written anywhere else in the file.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

namespace {

struct Patch {
  double row, col, radius;  // centre in (ring, column) units and radius in rings
};

struct Options {
  std::string output;
  uint64_t faces = 1000000;
  double noise = 0;
  int holes = 0, sheets = 0, flipped = 0;
  bool shuffle = false, soup = false, stl = false, statue = false, colors = false;
  uint64_t patch = 0;  // statue patch side in vertices; 0 picks one from the size
  uint64_t seed = 1;
};

uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

double unit(uint64_t x) { return double(mix(x) >> 11) * (1.0 / 9007199254740992.0); }

// A bijection on [0, n) by cycle-walking a 4-round Feistel network on the next power of four.
class Permutation {
 public:
  Permutation(uint64_t n, uint64_t seed) : n_(n), seed_(seed) {
    while ((uint64_t(1) << (2 * half_bits_)) < n) ++half_bits_;
  }
  uint64_t operator()(uint64_t i) const {
    do i = round(i);
    while (i >= n_);
    return i;
  }

 private:
  uint64_t round(uint64_t x) const {
    const uint64_t mask = (uint64_t(1) << half_bits_) - 1;
    uint64_t l = x >> half_bits_, r = x & mask;
    for (int k = 0; k < 4; ++k) {
      const uint64_t t = l ^ (mix(r ^ (seed_ + uint64_t(k) * 0x51ed27ull)) & mask);
      l = r;
      r = t;
    }
    return (l << half_bits_) | r;
  }
  uint64_t n_, seed_;
  int half_bits_ = 1;
};

class Blob {
 public:
  Blob(const Options& o) : o_(o) {
    rings_ = std::max<uint64_t>(3, uint64_t(std::sqrt(double(o.faces) / 4.0)));
    cols_ = 2 * rings_;
    auto patches = [&](int count, uint64_t salt) {
      std::vector<Patch> out;
      for (int k = 0; k < count; ++k)
        out.push_back({2 + unit(o.seed * 977 + salt + uint64_t(k) * 3) * double(rings_ - 4),
                       unit(o.seed * 977 + salt + uint64_t(k) * 3 + 1) * double(cols_),
                       double(rings_) * (0.01 + 0.03 * unit(o.seed * 977 + salt + uint64_t(k) * 3 + 2))});
      return out;
    };
    holes_ = patches(o.holes, 11);
    sheets_ = patches(o.sheets, 101);
    flipped_ = patches(o.flipped, 1001);
    if (o.statue) {
      makeStatueTables();
      makePatches();
    }
  }

  uint64_t baseFaces() const { return 2 * cols_ * (rings_ - 1); }
  uint64_t baseVertices() const { return 2 + cols_ * (rings_ - 1); }

  // Vertex of ring i (0 = north pole, rings_ = south pole), column j.
  std::array<double, 3> position(uint64_t i, uint64_t j, double lift) const {
    if (i == 0 || i == rings_) j = 0;
    j %= cols_;
    if (o_.statue) return statuePosition(i, j, lift);
    const double theta = std::numbers::pi * double(i) / double(rings_);
    const double phi = 2 * std::numbers::pi * double(j) / double(cols_);
    double r = 1 + 0.22 * std::sin(3 * theta) * std::cos(5 * phi) + 0.08 * std::sin(7 * phi + 2 * theta) +
               0.04 * std::cos(11 * theta - 3 * phi);
    if (o_.noise > 0 && i != 0 && i != rings_) r += o_.noise * (unit(o_.seed ^ (i * 0x1f1f1f1full + j)) - 0.5);
    r *= lift;
    return {r * std::sin(theta) * std::cos(phi), r * std::sin(theta) * std::sin(phi), r * std::cos(theta)};
  }
  uint64_t vertexIndex(uint64_t i, uint64_t j) const {
    if (i == 0) return 0;
    if (i == rings_) return 1;
    j %= cols_;
    if (!o_.statue) return 2 + (i - 1) * cols_ + j;
    const uint64_t pr = (i - 1) / patch_, pc = j / patch_;
    const uint64_t width = std::min(patch_, cols_ - pc * patch_);
    return 2 + patch_first_[pr * patch_cols_ + pc] + ((i - 1) - pr * patch_) * width + (j - pc * patch_);
  }
  // Calls f(ring, column) for every base vertex in index order.
  template <class F>
  void forEachVertex(F&& f) const {
    f(uint64_t(0), uint64_t(0));
    f(rings_, uint64_t(0));
    if (!o_.statue) {
      for (uint64_t i = 1; i < rings_; ++i)
        for (uint64_t j = 0; j < cols_; ++j) f(i, j);
      return;
    }
    forEachPatchVertex([&](uint64_t i, uint64_t j) { f(i, j); });
  }
  // Calls f(base face) for every base face in the scanner's order: patch by patch, and in a
  // patch the faces whose first lattice vertex (ring i >= 1, column j) is (i, j), row by row.
  template <class F>
  void forEachFaceInScanOrder(F&& f) const {
    const uint64_t band = 2 * cols_ * (rings_ - 2);
    forEachPatchVertex([&](uint64_t i, uint64_t j) {
      if (i == 1) f(j);  // north fan
      if (i + 1 < rings_) {
        f(cols_ + 2 * ((i - 1) * cols_ + j));
        f(cols_ + 2 * ((i - 1) * cols_ + j) + 1);
      }
      if (i + 1 == rings_) f(cols_ + band + j);  // south fan
    });
  }
  // Per-vertex colour: a smooth function of the position, as a scan's texture would be.
  static std::array<uint8_t, 3> colour(const std::array<double, 3>& p) {
    auto channel = [](double v) { return uint8_t(std::clamp(std::lround(127.5 + 127.5 * v), 0l, 255l)); };
    return {channel(std::sin(4 * p[0] + 1)), channel(std::sin(3 * p[1] + 2) * std::cos(2 * p[2])),
            channel(std::sin(5 * p[2] - p[0]))};
  }
  // Corners (ring, column) of base face f, counter-clockwise seen from outside.
  std::array<std::array<uint64_t, 2>, 3> corners(uint64_t f) const {
    if (f < cols_) return {{{0, 0}, {1, f}, {1, f + 1}}};
    f -= cols_;
    const uint64_t band = 2 * cols_ * (rings_ - 2);
    if (f < band) {
      const uint64_t q = f / 2, i = 1 + q / cols_, j = q % cols_;
      if (f % 2 == 0) return {{{i, j}, {i + 1, j}, {i + 1, j + 1}}};
      return {{{i, j}, {i + 1, j + 1}, {i, j + 1}}};
    }
    const uint64_t j = f - band;
    return {{{rings_ - 1, j}, {rings_, 0}, {rings_ - 1, j + 1}}};
  }
  static bool inPatch(const std::vector<Patch>& patches, double row, double col, double cols) {
    for (const Patch& p : patches) {
      double dc = std::fabs(col - p.col);
      dc = std::min(dc, cols - dc);
      if ((row - p.row) * (row - p.row) + dc * dc < p.radius * p.radius) return true;
    }
    return false;
  }
  void centre(uint64_t f, double& row, double& col) const {
    const auto c = corners(f);
    row = double(c[0][0] + c[1][0] + c[2][0]) / 3;
    col = double(c[0][1] + c[1][1] + c[2][1]) / 3;
  }
  bool isHole(uint64_t f) const {
    double r, c;
    centre(f, r, c);
    return inPatch(holes_, r, c, double(cols_));
  }
  bool isSheet(uint64_t f) const {
    double r, c;
    centre(f, r, c);
    return inPatch(sheets_, r, c, double(cols_));
  }
  bool isFlipped(uint64_t f) const {
    double r, c;
    centre(f, r, c);
    return inPatch(flipped_, r, c, double(cols_));
  }

 private:
  // The statue's radius is a sum of separable terms f(theta) g(phi): low harmonics, a ripple and
  // Gaussian bumps (ridges and dents); tabled per ring and per column so that writing half a
  // billion faces costs no transcendental function per vertex.
  static constexpr int kStatueTerms = 26;
  void makeStatueTables() {
    ring_terms_.resize((rings_ + 1) * (kStatueTerms + 2));
    col_terms_.resize(cols_ * (kStatueTerms + 2));
    struct Bump {
      double theta, phi, width, height;
    };
    std::vector<Bump> bumps;
    for (int k = 0; k < kStatueTerms - 6; ++k) {
      const uint64_t key = o_.seed * 7919 + uint64_t(k) * 4;
      bumps.push_back({0.3 + 2.5 * unit(key), 2 * std::numbers::pi * unit(key + 1), 0.08 + 0.25 * unit(key + 2),
                       (unit(key + 3) - 0.45) * 0.16});
    }
    for (uint64_t i = 0; i <= rings_; ++i) {
      const double t = std::numbers::pi * double(i) / double(rings_);
      double* r = &ring_terms_[i * (kStatueTerms + 2)];
      const double harmonics[6] = {0.22 * std::sin(3 * t),  0.08 * std::cos(2 * t),  0.08 * std::sin(2 * t),
                                   0.04 * std::cos(11 * t), 0.04 * std::sin(11 * t), 0.015 * std::sin(23 * t)};
      for (int k = 0; k < 6; ++k) r[k] = harmonics[k];
      for (int k = 6; k < kStatueTerms; ++k) {
        const Bump& b = bumps[size_t(k - 6)];
        r[k] = b.height * std::exp(-(t - b.theta) * (t - b.theta) / (b.width * b.width));
      }
      r[kStatueTerms] = std::sin(t);
      r[kStatueTerms + 1] = std::cos(t);
    }
    for (uint64_t j = 0; j < cols_; ++j) {
      const double p = 2 * std::numbers::pi * double(j) / double(cols_);
      double* c = &col_terms_[j * (kStatueTerms + 2)];
      const double harmonics[6] = {std::cos(5 * p), std::sin(7 * p), std::cos(7 * p),
                                   std::cos(3 * p), std::sin(3 * p), std::cos(19 * p)};
      for (int k = 0; k < 6; ++k) c[k] = harmonics[k];
      for (int k = 6; k < kStatueTerms; ++k) {
        const Bump& b = bumps[size_t(k - 6)];
        double d = std::fabs(p - b.phi);
        d = std::min(d, 2 * std::numbers::pi - d);
        c[k] = std::exp(-d * d / (b.width * b.width));
      }
      c[kStatueTerms] = std::cos(p);
      c[kStatueTerms + 1] = std::sin(p);
    }
  }
  std::array<double, 3> statuePosition(uint64_t i, uint64_t j, double lift) const {
    const double* r = &ring_terms_[i * (kStatueTerms + 2)];
    const double* c = &col_terms_[j * (kStatueTerms + 2)];
    double radius = 1;
    for (int k = 0; k < kStatueTerms; ++k) radius += r[k] * c[k];
    if (o_.noise > 0 && i != 0 && i != rings_) radius += o_.noise * (unit(o_.seed ^ (i * 0x1f1f1f1full + j)) - 0.5);
    radius *= lift;
    const double s = r[kStatueTerms];
    return {radius * s * c[kStatueTerms], radius * s * c[kStatueTerms + 1], radius * r[kStatueTerms + 1]};
  }
  // Patches of patch_ x patch_ lattice vertices (rings 1 .. rings_ - 1), in a shuffled order.
  void makePatches() {
    patch_ = o_.patch ? o_.patch : std::clamp<uint64_t>(rings_ / 4, 4, 384);
    patch_rows_ = (rings_ - 1 + patch_ - 1) / patch_;
    patch_cols_ = (cols_ + patch_ - 1) / patch_;
    const uint64_t count = patch_rows_ * patch_cols_;
    const Permutation order(count, o_.seed * 31 + 7);
    patch_order_.resize(count);
    patch_first_.resize(count);
    uint64_t first = 0;
    for (uint64_t k = 0; k < count; ++k) {
      const uint64_t p = order(k);
      patch_order_[k] = p;
      patch_first_[p] = first;
      first += patchRows(p / patch_cols_) * patchWidth(p % patch_cols_);
    }
  }
  uint64_t patchRows(uint64_t pr) const { return std::min(patch_, rings_ - 1 - pr * patch_); }
  uint64_t patchWidth(uint64_t pc) const { return std::min(patch_, cols_ - pc * patch_); }
  template <class F>
  void forEachPatchVertex(F&& f) const {
    for (uint64_t p : patch_order_) {
      const uint64_t pr = p / patch_cols_, pc = p % patch_cols_;
      for (uint64_t i = 1 + pr * patch_; i < 1 + pr * patch_ + patchRows(pr); ++i)
        for (uint64_t j = pc * patch_; j < pc * patch_ + patchWidth(pc); ++j) f(i, j);
    }
  }

  const Options& o_;
  uint64_t rings_, cols_;
  std::vector<Patch> holes_, sheets_, flipped_;
  std::vector<double> ring_terms_, col_terms_;
  uint64_t patch_ = 1, patch_rows_ = 0, patch_cols_ = 0;
  std::vector<uint64_t> patch_order_, patch_first_;
};

class Out {
 public:
  explicit Out(const std::string& path) : file_(std::fopen(path.c_str(), "wb")) { buf_.reserve(1 << 20); }
  ~Out() {
    if (file_) std::fclose(file_);
  }
  bool ok() const { return file_ && !failed_; }
  void put(const void* p, size_t n) {
    buf_.insert(buf_.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
    if (buf_.size() >= (1 << 20)) flush();
  }
  void flush() {
    if (file_ && !buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), file_) != buf_.size()) failed_ = true;
    buf_.clear();
  }
  bool close() {
    flush();
    const bool ok = file_ && !failed_ && std::fclose(file_) == 0;
    file_ = nullptr;
    return ok;
  }

 private:
  std::FILE* file_;
  std::vector<char> buf_;
  bool failed_ = false;
};

int run(const Options& o) {
  const Blob blob(o);
  const uint64_t base = blob.baseFaces();
  // Emission slots: the base faces (holes skipped when emitted), then one slot per sheet face.
  // The sheet patches are small, so their face list is the only thing kept in memory.
  std::vector<uint64_t> sheet_faces;
  uint64_t holes = 0;
  for (uint64_t f = 0; f < base; ++f) {
    if (blob.isHole(f)) ++holes;
    if (blob.isSheet(f)) sheet_faces.push_back(f);
  }
  const uint64_t slots = base + sheet_faces.size();
  const uint64_t total = slots - holes;
  const uint64_t vertices = o.soup ? 3 * total : blob.baseVertices() + 3 * sheet_faces.size();
  const Permutation perm(slots, o.seed);

  Out out(o.output);
  if (!out.ok()) {
    std::fprintf(stderr, "meshgen: cannot write %s: %s\n", o.output.c_str(), std::strerror(errno));
    return 1;
  }
  const bool colors = o.colors || o.statue;
  auto putFloat3 = [&](const std::array<double, 3>& p) {
    const float v[3] = {float(p[0]), float(p[1]), float(p[2])};
    out.put(v, sizeof v);
  };
  auto putVertex = [&](const std::array<double, 3>& p) {
    putFloat3(p);
    if (colors) out.put(Blob::colour(p).data(), 3);
  };
  constexpr double kSheetLift = 1.003;
  // Calls f(corner positions, indices into the indexed vertex array) per emitted face in order.
  auto forEachFace = [&](auto&& f) {
    auto emit = [&](uint64_t slot) {
      std::array<std::array<double, 3>, 3> p;
      std::array<uint32_t, 3> idx;
      if (slot < base) {
        if (blob.isHole(slot)) return;
        auto c = blob.corners(slot);
        if (blob.isFlipped(slot)) std::swap(c[1], c[2]);
        for (int n = 0; n < 3; ++n) {
          p[n] = blob.position(c[n][0], c[n][1], 1);
          idx[n] = uint32_t(blob.vertexIndex(c[n][0], c[n][1]));
        }
      } else {
        const uint64_t s = slot - base;
        const auto c = blob.corners(sheet_faces[s]);
        for (int n = 0; n < 3; ++n) {
          p[n] = blob.position(c[n][0], c[n][1], kSheetLift);
          idx[n] = uint32_t(blob.baseVertices() + 3 * s + uint64_t(n));
        }
      }
      f(p, idx);
    };
    if (o.statue && !o.shuffle) {
      blob.forEachFaceInScanOrder([&](uint64_t face) {
        if (!blob.isHole(face)) emit(face);
      });
      for (uint64_t s = 0; s < sheet_faces.size(); ++s) emit(base + s);
      return;
    }
    for (uint64_t k = 0; k < slots; ++k) emit(o.shuffle ? perm(k) : k);
  };

  if (o.stl) {
    char header[80] = "meshgen binary STL";
    out.put(header, 80);
    const uint32_t n = uint32_t(total);
    out.put(&n, 4);
    forEachFace([&](const auto& p, const auto&) {
      const float normal[3] = {0, 0, 0};
      out.put(normal, sizeof normal);
      for (const auto& q : p) putFloat3(q);
      const uint16_t attr = 0;
      out.put(&attr, 2);
    });
  } else {
    const std::string header = "ply\nformat binary_little_endian 1.0\ncomment meshgen\nelement vertex " +
                               std::to_string(vertices) + "\nproperty float x\nproperty float y\nproperty float z\n" +
                               (colors ? "property uchar red\nproperty uchar green\nproperty uchar blue\n" : "") +
                               "element face " + std::to_string(total) +
                               "\nproperty list uchar int vertex_indices\nend_header\n";
    out.put(header.data(), header.size());
    if (o.soup) {
      forEachFace([&](const auto& p, const auto&) {
        for (const auto& q : p) putVertex(q);
      });
    } else {
      blob.forEachVertex([&](uint64_t i, uint64_t j) { putVertex(blob.position(i, j, 1)); });
      for (uint64_t s = 0; s < sheet_faces.size(); ++s) {
        const auto c = blob.corners(sheet_faces[s]);
        for (int n = 0; n < 3; ++n) putVertex(blob.position(c[n][0], c[n][1], kSheetLift));
      }
    }
    uint32_t next = 0;
    forEachFace([&](const auto&, const auto& idx) {
      char rec[13];
      rec[0] = 3;
      uint32_t i3[3] = {idx[0], idx[1], idx[2]};
      if (o.soup) i3[0] = next++, i3[1] = next++, i3[2] = next++;
      std::memcpy(rec + 1, i3, 12);
      out.put(rec, 13);
    });
  }
  if (!out.close()) {
    std::fprintf(stderr, "meshgen: write to %s failed: %s\n", o.output.c_str(), std::strerror(errno));
    return 1;
  }
  std::fprintf(stderr, "meshgen: %s: %llu faces, %llu vertices\n", o.output.c_str(), (unsigned long long)total,
               (unsigned long long)(o.stl ? 3 * total : vertices));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("meshgen: huge scan-like triangle meshes as binary PLY or STL, in bounded memory");
  Options o;
  app.add_option("output", o.output, "Output file (.ply, or .stl with --stl)")->required();
  app.add_option("-n,--faces", o.faces, "About this many faces (default 1000000)");
  app.add_option("--noise", o.noise, "Radial noise amplitude (the blob's radius is about 1)");
  app.add_option("--holes", o.holes, "Number of holes");
  app.add_option("--sheets", o.sheets, "Number of overlapping sheets");
  app.add_option("--flipped", o.flipped, "Number of patches with reversed winding");
  app.add_flag("--shuffle", o.shuffle, "Shuffle the face order");
  app.add_flag("--soup", o.soup, "Three own vertices per face (no shared vertex array)");
  app.add_flag("--stl", o.stl, "Write binary STL");
  app.add_option("--seed", o.seed, "Seed of the defects, the shuffle and the statue's bumps and patch order");
  app.add_flag("--statue", o.statue,
               "A bumpy scanned statue: coloured vertices, written patch by patch as a range scanner would");
  app.add_option("--patch", o.patch, "Statue patch side in vertices (default: from the size, at most 384)");
  app.add_flag("--colors", o.colors, "Per-vertex uchar red, green, blue (implied by --statue)");
  CLI11_PARSE(app, argc, argv);
  return run(o);
}
