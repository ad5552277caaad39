#include "autogdm/formats/stl_file.hpp"

#include <assimp/scene.h>

#include <assimp/Exporter.hpp>
#include <cmath>
#include <cstring>
#include <sstream>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace fs = std::filesystem;

Vec3 triangle_normal(const Triangle& t) {
  Vec3 u{t.v[1].x - t.v[0].x, t.v[1].y - t.v[0].y, t.v[1].z - t.v[0].z};
  Vec3 w{t.v[2].x - t.v[0].x, t.v[2].y - t.v[0].y, t.v[2].z - t.v[0].z};
  Vec3 n{u.y * w.z - u.z * w.y, u.z * w.x - u.x * w.z, u.x * w.y - u.y * w.x};
  double length = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
  if (length == 0) return {};
  return {n.x / length, n.y / length, n.z / length};
}

std::string format_point(const Vec3& p, std::string_view separator) {
  std::string out = format_number(p.x);
  out += separator;
  out += format_number(p.y);
  out += separator;
  out += format_number(p.z);
  return out;
}

std::string encode_ascii_stl(const StlModel& model) {
  std::string out;
  auto append_vec = [&out](const Vec3& p) {
    out += format_point(p);
    out += '\n';
  };
  for (const StlSolid& solid : model) {
    out += "solid " + solid.name + "\n";
    for (const Triangle& t : solid.triangles) {
      Vec3 n = triangle_normal(t);
      // Normals are exact multiples of the axes for our geometry; avoid printing "-0".
      out += "  facet normal ";
      append_vec({n.x + 0.0, n.y + 0.0, n.z + 0.0});
      out += "    outer loop\n";
      for (const Vec3& p : t.v) {
        out += "      vertex ";
        append_vec(p);
      }
      out += "    endloop\n  endfacet\n";
    }
    out += "endsolid " + solid.name + "\n";
  }
  return out;
}

void write_ascii_stl(const fs::path& path, const StlModel& model) {
  write_file_atomic(path, encode_ascii_stl(model));
}

void write_binary_stl(const fs::path& path, const StlModel& model) {
  aiScene scene;
  scene.mRootNode = new aiNode();
  scene.mNumMaterials = 1;
  scene.mMaterials = new aiMaterial* [1] { new aiMaterial() };
  scene.mNumMeshes = static_cast<unsigned>(model.size());
  scene.mMeshes = new aiMesh*[model.size()];
  scene.mRootNode->mNumMeshes = scene.mNumMeshes;
  scene.mRootNode->mMeshes = new unsigned[model.size()];
  for (size_t s = 0; s < model.size(); ++s) {
    const StlSolid& solid = model[s];
    auto* mesh = new aiMesh();
    scene.mMeshes[s] = mesh;
    scene.mRootNode->mMeshes[s] = static_cast<unsigned>(s);
    mesh->mName = aiString(solid.name);
    mesh->mMaterialIndex = 0;
    mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    unsigned count = static_cast<unsigned>(solid.triangles.size());
    mesh->mNumVertices = 3 * count;
    mesh->mVertices = new aiVector3D[3 * count];
    mesh->mNormals = new aiVector3D[3 * count];
    mesh->mNumFaces = count;
    mesh->mFaces = new aiFace[count];
    for (unsigned t = 0; t < count; ++t) {
      Vec3 n = triangle_normal(solid.triangles[t]);
      mesh->mFaces[t].mNumIndices = 3;
      mesh->mFaces[t].mIndices = new unsigned[3];
      for (unsigned k = 0; k < 3; ++k) {
        const Vec3& p = solid.triangles[t].v[k];
        mesh->mVertices[3 * t + k] = aiVector3D(float(p.x), float(p.y), float(p.z));
        mesh->mNormals[3 * t + k] = aiVector3D(float(n.x), float(n.y), float(n.z));
        mesh->mFaces[t].mIndices[k] = 3 * t + k;
      }
    }
  }
  AtomicFile file(path);
  Assimp::Exporter exporter;
  if (exporter.Export(&scene, "stlb", file.temp_path().string()) != aiReturn_SUCCESS) {
    throw Error(path.string() +
                ": assimp could not write binary STL: " + exporter.GetErrorString());
  }
  file.commit();
}

namespace {

StlModel read_binary_stl(const fs::path& path, const std::string& bytes) {
  if (bytes.size() < 84) throw Error(path.string() + ": binary STL is shorter than its header");
  uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  if (bytes.size() != 84 + size_t(count) * 50) {
    throw Error(path.string() + ": binary STL says " + std::to_string(count) +
                " triangles but has " + std::to_string(bytes.size()) + " bytes (expected " +
                std::to_string(84 + size_t(count) * 50) + ")");
  }
  StlSolid solid{"binary", {}};
  for (uint32_t t = 0; t < count; ++t) {
    const char* record = bytes.data() + 84 + size_t(t) * 50 + 12;
    Triangle tri;
    for (int k = 0; k < 3; ++k) {
      float xyz[3];
      std::memcpy(xyz, record + 12 * k, 12);
      tri.v[k] = {xyz[0], xyz[1], xyz[2]};
    }
    solid.triangles.push_back(tri);
  }
  return {solid};
}

}  // namespace

StlModel read_stl(const fs::path& path) {
  std::string bytes = read_file_bytes(path);
  bool ascii = bytes.rfind("solid", 0) == 0 && bytes.find("facet") != std::string::npos;
  if (!ascii) return read_binary_stl(path, bytes);

  StlModel model;
  std::istringstream in(bytes);
  std::string line;
  int line_number = 0;
  StlSolid* current = nullptr;
  Triangle tri;
  int vertices = 0;
  auto fail = [&](const std::string& what) {
    throw Error(path.string() + ":" + std::to_string(line_number) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_number;
    std::istringstream words(line);
    std::string word;
    if (!(words >> word)) continue;
    if (word == "solid") {
      if (current) fail("'solid' inside another solid");
      std::string name;
      std::getline(words >> std::ws, name);
      model.push_back({name, {}});
      current = &model.back();
    } else if (word == "endsolid") {
      if (!current) fail("'endsolid' without 'solid'");
      if (vertices != 0)
        fail("solid ends inside a facet (" + std::to_string(vertices) +
             " vertices without 'endloop')");
      current = nullptr;
    } else if (word == "vertex") {
      if (!current) fail("vertex outside a solid");
      if (vertices == 3) fail("facet with more than three vertices");
      std::string x, y, z;
      if (!(words >> x >> y >> z)) fail("vertex needs three numbers");
      try {
        tri.v[vertices++] = {parse_double(x, "vertex x"), parse_double(y, "vertex y"),
                             parse_double(z, "vertex z")};
      } catch (const Error& e) {
        fail(e.what());
      }
    } else if (word == "endloop") {
      if (!current) fail("'endloop' outside a solid");  // (the fuzzer found it: a null solid)
      if (vertices != 3) fail("facet with " + std::to_string(vertices) + " vertices");
      current->triangles.push_back(tri);
      vertices = 0;
    } else if (word != "facet" && word != "outer" && word != "endfacet") {
      fail("unexpected '" + word + "'");
    }
  }
  if (current) throw Error(path.string() + ": truncated: solid '" + current->name + "' never ends");
  return model;
}

}  // namespace autogdm
