#include "autogdm/formats/stl_file.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <clocale>
#include <fstream>
#include <locale>

#include "autogdm/formats/error.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

StlModel tetrahedron() {
  Vec3 a{0, 0, 0}, b{1.5, 0, 0}, c{0, 0.25, 0}, d{0, 0, 0.1};
  return {{"bottom", {{{a, c, b}}}}, {"sides", {{{a, b, d}}, {{a, d, c}}, {{b, c, d}}}}};
}

}  // namespace

TEST(StlFile, AsciiRoundTripKeepsNamesAndNumbers) {
  test::TempDir dir;
  write_ascii_stl(dir / "t.stl", tetrahedron());
  StlModel back = read_stl(dir / "t.stl");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].name, "bottom");
  EXPECT_EQ(back[1].triangles.size(), 3u);
  EXPECT_EQ(back[1].triangles[0].v[1], (Vec3{1.5, 0, 0}));
}

TEST(StlFile, NoCommaUnderDecimalCommaLocale) {
  const char* name = "de_DE.UTF-8";
  ASSERT_NE(std::setlocale(LC_ALL, name), nullptr)
      << "locale " << name << " missing; run scripts/setup.sh";
  std::locale::global(std::locale(name));
  std::string text = encode_ascii_stl(tetrahedron());
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
  EXPECT_EQ(text.find(','), std::string::npos);
  EXPECT_NE(text.find("vertex 1.5 0 0"), std::string::npos);
}

TEST(StlFile, AssimpReadsOurAsciiAndWritesBinary) {
  test::TempDir dir;
  write_ascii_stl(dir / "t.stl", tetrahedron());
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "t.stl").string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  unsigned faces = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) faces += scene->mMeshes[m]->mNumFaces;
  EXPECT_EQ(faces, 4u);

  write_binary_stl(dir / "b.stl", tetrahedron());
  EXPECT_EQ(std::filesystem::file_size(dir / "b.stl"), 84u + 4u * 50u);
  StlModel back = read_stl(dir / "b.stl");
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].triangles.size(), 4u);
}

TEST(StlFile, MalformedFilesNameFileAndLine) {
  test::TempDir dir;
  std::ofstream(dir / "bad.stl") << "solid x\n facet normal 0 0 1\n outer loop\n vertex 1 2\n";
  try {
    read_stl(dir / "bad.stl");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.stl:4"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "short.stl", std::ios::binary) << std::string(90, '\0');
  EXPECT_THROW(read_stl(dir / "short.stl"), Error);
  // A facet's vertices, then 'endsolid', then its 'endloop' (the fuzzer's find: it crashed on the
  // missing solid): refused at the endsolid, naming the line.
  std::ofstream(dir / "late.stl")
      << "solid floor\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n"
         " vertex 0 1 0\n endsolid floor\n endloop\n endfacet\n";
  EXPECT_TRUE(test::has(test::error_of([&] { read_stl(dir / "late.stl"); }),
                        "late.stl:7: solid ends inside a facet"));
  std::ofstream(dir / "loose.stl") << "solid a\n facet normal 0 0 1\nendsolid a\n endloop\n";
  EXPECT_TRUE(test::has(test::error_of([&] { read_stl(dir / "loose.stl"); }),
                        "loose.stl:4: 'endloop' outside a solid"));
}

}  // namespace autogdm
