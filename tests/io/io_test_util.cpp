#include "io_test_util.h"

#include <gtest/gtest.h>
#include <zstd.h>

#include <bit>
#include <boost/iostreams/filter/gzip.hpp>
#include <boost/iostreams/filtering_stream.hpp>
#include <charconv>
#include <cstring>
#include <fstream>
#include <sstream>

#include "support/test_env.h"

namespace mi::test {

const uint32_t kCubeQuads[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};

IndexedMesh cubeMesh() {
  IndexedMesh m;
  m.positions = {{0, 0, 0}, {3, 0, 0}, {3, 3, 0}, {0, 3, 0}, {0, 0, 3}, {3, 0, 3}, {3, 3, 3}, {0, 3, 3}};
  for (const auto& q : kCubeQuads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

std::string writeTempFile(const std::string& name, std::string_view bytes) {
  const std::string path = tempDir() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  EXPECT_TRUE(out.good()) << path;
  return path;
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string gzipBytes(std::string_view bytes) {
  namespace bio = boost::iostreams;
  std::ostringstream sink;
  {
    bio::filtering_ostream out;
    out.push(bio::gzip_compressor());
    out.push(sink);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  return sink.str();
}

std::string zstdBytes(std::string_view bytes) {
  // Streaming compression, so the frame has no content size: the reader must not rely on it.
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  std::string out;
  std::string chunk(ZSTD_CStreamOutSize(), '\0');
  ZSTD_inBuffer in{bytes.data(), bytes.size(), 0};
  size_t left = 0;
  do {
    ZSTD_outBuffer o{chunk.data(), chunk.size(), 0};
    left = ZSTD_compressStream2(cctx, &o, &in, ZSTD_e_end);
    EXPECT_FALSE(ZSTD_isError(left));
    out.append(chunk.data(), o.pos);
  } while (left != 0 && !ZSTD_isError(left));
  ZSTD_freeCCtx(cctx);
  return out;
}

namespace {

size_t typeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "double" || t == "float64") return 8;
  return 4;
}
bool isFloat(const std::string& t) { return t == "float" || t == "float32" || t == "double" || t == "float64"; }
bool isSigned(const std::string& t) {
  return t == "char" || t == "int8" || t == "short" || t == "int16" || t == "int" || t == "int32";
}

/// Appends one PLY value of type `t`, ascii or binary.
void put(std::string& out, const PlyBuild& o, const std::string& t, double v) {
  if (o.format == "ascii") {
    char text[32];
    auto r = isFloat(t) ? std::to_chars(text, text + 32, v) : std::to_chars(text, text + 32, static_cast<int64_t>(v));
    out.append(text, r.ptr);
    out += ' ';
    return;
  }
  unsigned char bytes[8];
  const size_t n = typeSize(t);
  uint64_t bits = 0;
  if (t == "float" || t == "float32") {
    bits = std::bit_cast<uint32_t>(static_cast<float>(v));
  } else if (t == "double" || t == "float64") {
    bits = std::bit_cast<uint64_t>(v);
  } else {
    bits = isSigned(t) ? static_cast<uint64_t>(static_cast<int64_t>(v)) : static_cast<uint64_t>(v);
  }
  for (size_t i = 0; i < n; ++i) {
    const size_t shift = 8 * (o.format == "binary_big_endian" ? n - 1 - i : i);
    bytes[i] = static_cast<unsigned char>(bits >> shift);
  }
  out.append(reinterpret_cast<const char*>(bytes), n);
}

void endItem(std::string& out, const PlyBuild& o) {
  if (o.format != "ascii") return;
  out.pop_back();
  out += o.crlf ? "\r\n" : "\n";
}

}  // namespace

std::string buildPly(const IndexedMesh& mesh, const PlyBuild& o) {
  const char* nl = o.crlf ? "\r\n" : "\n";
  const size_t faces = o.quads ? 6 : mesh.triangles.size();
  std::string h = std::string("ply") + nl + "format " + o.format + " 1.0" + nl + "comment built by io_test" + nl;
  if (o.extras) h += std::string("obj_info extras") + nl;
  if (o.extras) h += std::string("element material 2") + nl + "property list uchar float weights" + nl;
  h += "element vertex " + std::to_string(mesh.positions.size()) + nl;
  if (o.extras) h += std::string("property uchar red") + nl + "property list ushort int ids" + nl;
  for (const char* a : {"x", "y", "z"}) h += "property " + o.coord_type + " " + a + nl;
  if (o.extras) h += std::string("property double confidence") + nl;
  h += "element face " + std::to_string(faces) + nl;
  if (o.extras) h += std::string("property list uchar float texcoord") + nl;
  h += "property list " + o.count_type + " " + o.index_type + " " + o.index_name + nl;
  if (o.extras) h += std::string("property int flags") + nl + "element edge 1" + nl + "property int v1" + nl;
  h += std::string("end_header") + nl;
  std::string& out = h;
  if (o.extras) {
    for (int m = 0; m < 2; ++m) {
      put(out, o, "uchar", 2);
      put(out, o, "float", 0.5);
      put(out, o, "float", 1.5);
      endItem(out, o);
    }
  }
  for (const Vec3d& p : mesh.positions) {
    if (o.extras) {
      put(out, o, "uchar", 200);
      put(out, o, "ushort", 1);
      put(out, o, "int", 77);
    }
    for (int a = 0; a < 3; ++a) put(out, o, o.coord_type, p[a]);
    if (o.extras) put(out, o, "double", 0.25);
    endItem(out, o);
  }
  for (size_t f = 0; f < faces; ++f) {
    if (o.extras) {
      put(out, o, "uchar", 2);
      put(out, o, "float", 0.0);
      put(out, o, "float", 1.0);
    }
    const size_t n = o.quads ? 4 : 3;
    put(out, o, o.count_type, static_cast<double>(n));
    for (size_t k = 0; k < n; ++k) put(out, o, o.index_type, o.quads ? kCubeQuads[f][k] : mesh.triangles[f][k]);
    if (o.extras) put(out, o, "int", -5);
    endItem(out, o);
  }
  if (o.extras) {
    put(out, o, "int", 3);
    endItem(out, o);
  }
  return out;
}

std::string buildStlAscii(const IndexedMesh& mesh, bool upper_case, int solids) {
  auto kw = [&](std::string s) {
    if (upper_case) {
      for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    return s;
  };
  std::string out;
  const size_t per_solid = (mesh.triangles.size() + solids - 1) / solids;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (t % per_solid == 0) out += kw("solid") + " part" + std::to_string(t / per_solid) + "\n";
    out += "  " + kw("facet normal") + " 0 0 1\n    " + kw("outer loop") + "\n";
    for (uint32_t v : mesh.triangles[t]) {
      std::ostringstream line;
      line.precision(9);
      const Vec3d& p = mesh.positions[v];
      line << "      " << kw("vertex") << " " << p.x << " " << p.y << " " << p.z << "\n";
      out += line.str();
    }
    out += "    " + kw("endloop") + "\n  " + kw("endfacet") + "\n";
    if ((t + 1) % per_solid == 0 || t + 1 == mesh.triangles.size()) {
      out += kw("endsolid") + " part" + std::to_string(t / per_solid) + "\n";
    }
  }
  return out;
}

std::string buildStlBinary(const IndexedMesh& mesh, std::string header) {
  header.resize(80, '\0');
  std::string out = header;
  auto put32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) out += static_cast<char>(v >> (8 * i));
  };
  put32(static_cast<uint32_t>(mesh.triangles.size()));
  for (const TriangleIndices& t : mesh.triangles) {
    for (int a = 0; a < 3; ++a) put32(0);
    for (uint32_t v : t) {
      for (int a = 0; a < 3; ++a) put32(std::bit_cast<uint32_t>(static_cast<float>(mesh.positions[v][a])));
    }
    out += std::string(2, '\0');
  }
  return out;
}

IndexedMesh readOk(const std::string& path, ooc::ReadReport* report) {
  IndexedMesh mesh;
  const Status status = ooc::readMesh(path, mesh, report);
  EXPECT_TRUE(status.isOk()) << status.toString();
  return mesh;
}

void expectSameMesh(const IndexedMesh& actual, const IndexedMesh& expected) {
  ASSERT_EQ(actual.positions.size(), expected.positions.size());
  ASSERT_EQ(actual.triangles.size(), expected.triangles.size());
  for (size_t v = 0; v < expected.positions.size(); ++v) {
    EXPECT_EQ(actual.positions[v], expected.positions[v]) << "vertex " << v;
  }
  for (size_t t = 0; t < expected.triangles.size(); ++t) {
    EXPECT_EQ(actual.triangles[t], expected.triangles[t]) << "triangle " << t;
  }
}

void expectSameSoup(const IndexedMesh& actual, const IndexedMesh& expected) {
  ASSERT_EQ(actual.triangles.size(), expected.triangles.size());
  for (size_t t = 0; t < expected.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(actual.positions[actual.triangles[t][k]], expected.positions[expected.triangles[t][k]])
          << "triangle " << t << " corner " << k;
    }
  }
}

}  // namespace mi::test
