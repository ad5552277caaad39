#include "openfoam_case.hpp"

#include <cctype>
#include <cmath>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

std::string header(const std::string& cls, const std::string& object,
                   const std::string& location = "") {
  std::string h =
      "/*--------------------------------*- C++ -*----------------------------------*\\\n"
      "  Written by autogdm for OpenFOAM v1912\n"
      "\\*---------------------------------------------------------------------------*/\n"
      "FoamFile\n{\n    version     2.0;\n    format      ascii;\n    class       " +
      cls + ";\n";
  if (!location.empty()) h += "    location    \"" + location + "\";\n";
  h += "    object      " + object + ";\n}\n\n";
  return h;
}

std::string n(double v) {
  return format_number(v);
}
std::string vec(const std::array<double, 3>& v) {
  // Appends, not "(" + ...: GCC 12 warns falsely (-Wrestrict, bug 105651) on that form.
  std::string out(1, '(');
  out += n(v[0]);
  out += ' ';
  out += n(v[1]);
  out += ' ';
  out += n(v[2]);
  out += ')';
  return out;
}

// "(L L)", built by appending for the same GCC reason as vec().
std::string vec2(int level) {
  std::string out(1, '(');
  out += std::to_string(level);
  out += ' ';
  out += std::to_string(level);
  out += ')';
  return out;
}

void put(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  write_file_atomic(path, text);
}

std::string block_mesh(const FoamCaseSpec& s) {
  const auto &a = s.box_min, &b = s.box_max;
  int cells[3];
  for (int k = 0; k < 3; ++k)
    cells[k] = std::max(1, int(std::lround((b[k] - a[k]) / s.background_cell)));
  std::string t = header("dictionary", "blockMeshDict", "system");
  t += "convertToMeters 1;\n\nvertices\n(\n";
  for (int z = 0; z < 2; ++z) {
    double zz = z ? b[2] : a[2];
    for (const auto& corner :
         {std::array<double, 3>{a[0], a[1], zz}, std::array<double, 3>{b[0], a[1], zz},
          std::array<double, 3>{b[0], b[1], zz}, std::array<double, 3>{a[0], b[1], zz}}) {
      t += "    ";
      t += vec(corner);
      t += '\n';
    }
  }
  t += ");\n\nblocks\n(\n    hex (0 1 2 3 4 5 6 7) (" + std::to_string(cells[0]) + " " +
       std::to_string(cells[1]) + " " + std::to_string(cells[2]) +
       ") simpleGrading (1 1 1)\n);\n\nedges ();\n\n";
  t += "boundary\n(\n    background\n    {\n        type patch;\n        faces\n        (\n"
       "            (3 7 6 2) (0 4 7 3) (2 6 5 1) (1 5 4 0) (0 3 2 1) (4 5 6 7)\n        );\n    "
       "}\n);\n";
  return t;
}

std::string snappy(const FoamCaseSpec& s) {
  std::string stl = s.stl.filename().string();
  std::string base = s.stl.stem().string();
  std::string level = vec2(s.surface_level);
  std::string t = header("dictionary", "snappyHexMeshDict", "system");
  t += std::string("castellatedMesh true;\nsnap            ") + (s.snap ? "true" : "false") +
       ";\naddLayers       false;\n\n";
  t += "geometry\n{\n    " + stl +
       "\n    {\n        type triSurfaceMesh;\n        name flow;\n        regions\n        {\n";
  for (const std::string& p : s.patches) t += "            " + p + " { name " + p + "; }\n";
  t += "        }\n    }\n";
  if (s.wall_band > 0)
    t += "    " + s.band_stl.filename().string() + "\n    {\n        type triSurfaceMesh;\n" +
         "        name solids;\n    }\n";
  t += "}\n\n";
  t += "castellatedMeshControls\n{\n    maxLocalCells 2000000;\n    maxGlobalCells 4000000;\n"
       "    minRefinementCells 0;\n    maxLoadUnbalance 0.10;\n    nCellsBetweenLevels " +
       std::to_string(s.cells_between_levels) + ";\n";
  t += "    features\n    (\n        { file \"" + base + ".eMesh\"; level " +
       std::to_string(s.surface_level) + "; }\n    );\n";
  t += "    refinementSurfaces\n    {\n        flow\n        {\n            level " + level +
       ";\n            patchInfo { type wall; }\n            regions\n            {\n";
  for (const std::string& p : s.patches) {
    bool open = p == s.inlet || p == s.outlet;
    bool horizontal = p == "floor" || p == "ceiling";
    t += "                " + p + " { level " + (horizontal ? vec2(s.floor_level) : level) +
         "; patchInfo { type " + (open ? "patch" : "wall") + "; } }\n";
  }
  t += "            }\n        }\n    }\n    resolveFeatureAngle 80;\n";
  if (s.wall_band > 0) {
    t += "    refinementRegions\n    {\n        solids { mode distance; levels ((" +
         n(s.wall_band) + " " + std::to_string(s.surface_level) + ")); }\n    }\n";
  } else {
    t += "    refinementRegions {}\n";
  }
  t += "    locationInMesh " + vec(s.location_in_mesh) +
       ";\n    allowFreeStandingZoneFaces true;\n}\n\n";
  t += "snapControls\n{\n    nSmoothPatch 3;\n    tolerance 2.0;\n    nSolveIter 30;\n    "
       "nRelaxIter 5;\n"
       "    nFeatureSnapIter 10;\n    implicitFeatureSnap false;\n    explicitFeatureSnap true;\n"
       "    multiRegionFeatureSnap false;\n}\n\n";
  t += "addLayersControls\n{\n    relativeSizes true;\n    layers {}\n    expansionRatio 1.0;\n"
       "    finalLayerThickness 0.3;\n    minThickness 0.1;\n    nGrow 0;\n    featureAngle 60;\n"
       "    nRelaxIter 3;\n    nSmoothSurfaceNormals 1;\n    nSmoothNormals 3;\n    "
       "nSmoothThickness 10;\n"
       "    maxFaceThicknessRatio 0.5;\n    maxThicknessToMedialRatio 0.3;\n    minMedialAxisAngle "
       "90;\n"
       "    nBufferCellsNoExtrude 0;\n    nLayerIter 50;\n}\n\n";
  t +=
      "meshQualityControls\n{\n    #includeEtc \"caseDicts/meshQualityDict\"\n    nSmoothScale 4;\n"
      "    errorReduction 0.75;\n}\n\nmergeTolerance 1e-6;\n";
  return t;
}

std::string feature_extract(const FoamCaseSpec& s) {
  std::string t = header("dictionary", "surfaceFeatureExtractDict", "system");
  t += s.stl.filename().string() +
       "\n{\n    extractionMethod extractFromSurface;\n    extractFromSurfaceCoeffs { "
       "includedAngle 120; }\n"
       "    subsetFeatures { nonManifoldEdges no; openEdges yes; }\n    writeObj no;\n}\n";
  return t;
}

std::string field(const std::string& cls, const std::string& object, const std::string& dimensions,
                  const std::string& internal, const std::string& walls, const std::string& inlet,
                  const std::string& outlet, const FoamCaseSpec& s) {
  std::string t = header(cls, object, "0");
  t += "dimensions      " + dimensions + ";\n\ninternalField   " + internal +
       ";\n\nboundaryField\n{\n";
  t += "    \".*\"\n    {\n        " + walls + "\n    }\n";
  t += "    " + s.inlet + "\n    {\n        " + inlet + "\n    }\n";
  t += "    " + s.outlet + "\n    {\n        " + outlet + "\n    }\n}\n";
  return t;
}

}  // namespace

std::string openfoam_path_problem(const fs::path& path) {
  const std::string text = fs::absolute(path).lexically_normal().string();
  for (size_t i = 0; i < text.size(); ++i) {
    unsigned char c = static_cast<unsigned char>(text[i]);
    std::string what;
    if (c == ' ')
      what = "a space";
    else if (c == '\'' || c == '"')
      what = std::string("a quote (") + char(c) + ")";
    else if (c == '\\')
      what = "a backslash";
    else if (c < 0x20 || c == 0x7f || std::isspace(c))
      what = "a control or whitespace character (code " + std::to_string(int(c)) + ")";
    if (!what.empty())
      return "'" + text + "' holds " + what + " at character " + std::to_string(i + 1) +
             ", which OpenFOAM cannot take in a case path (its file names refuse whitespace, "
             "quotes and backslashes); use a folder whose path has none";
  }
  return {};
}

void set_inlet_turbulence(FoamCaseSpec& spec, double intensity, double length_scale) {
  spec.k_inlet = 1.5 * std::pow(spec.inlet_speed * intensity, 2);
  spec.epsilon_inlet = std::pow(0.09, 0.75) * std::pow(spec.k_inlet, 1.5) / length_scale;
}

void write_solver_dictionaries(const FoamCaseSpec& s) {
  fs::path sys = s.case_dir / "system";
  bool steady = s.solver == "simpleFoam";
  std::string c = header("dictionary", "controlDict", "system");
  c += "application     " + s.solver +
       ";\nstartFrom       latestTime;\nstartTime       0;\nstopAt          endTime;\n";
  if (steady) {
    int interval = s.monitor_every > 0 ? s.monitor_every : s.iterations;
    c += "endTime         " + std::to_string(s.iterations) +
         ";\ndeltaT          1;\nwriteControl    timeStep;\n"
         "writeInterval   " +
         std::to_string(interval) + ";\n";
  } else {
    c += "endTime         " + n(s.end_time) + ";\ndeltaT          " + n(s.delta_t) +
         ";\nwriteControl    adjustableRunTime;\nwriteInterval   " + n(s.write_interval) +
         ";\nadjustTimeStep  yes;\nmaxCo           " + n(s.max_courant) + ";\nmaxDeltaT       1;\n";
  }
  bool monitored = steady && s.monitor_every > 0;
  // Watched: keep the last few writes (the watcher reads each as it appears). ASCII, though
  // binary is read too and was 3 s faster a solve: it moves points and fields in their last
  // digits, which was enough to flip a borderline flow of the mesh study (docs/solve.md).
  c += std::string("purgeWrite      ") + (monitored ? "4" : "0") +
       ";\nwriteFormat     ascii;\nwritePrecision  8;\nwriteCompression "
       "off;\ntimeFormat      general;\n"
       "timePrecision   8;\nrunTimeModifiable false;\n";
  if (monitored) {
    c += "\nfunctions\n{\n    autogdmStop\n    {\n        type    abort;\n"
         "        libs    (\"libutilityFunctionObjects.so\");\n        file    \"<case>/" +
         s.stop_file + "\";\n        action  noWriteNow;\n    }\n}\n";
  }
  put(sys / "controlDict", c);

  std::string schemes = header("dictionary", "fvSchemes", "system");
  schemes += std::string("ddtSchemes { default ") + (steady ? "steadyState" : "Euler") + "; }\n";
  schemes += "gradSchemes { default Gauss linear; grad(U) cellLimited Gauss linear 1; }\n";
  std::string bounded = steady ? "bounded " : "";  // steady convection needs the bounded form
  std::string momentum = s.convection == "linearUpwind" ? "linearUpwind grad(U)" : "upwind";
  schemes += "divSchemes\n{\n    default none;\n    div(phi,U) " + bounded + "Gauss " + momentum +
             ";\n"
             "    div(phi,k) " +
             bounded + "Gauss upwind;\n    div(phi,epsilon) " + bounded +
             "Gauss upwind;\n"
             "    div((nuEff*dev2(T(grad(U))))) Gauss linear;\n}\n";
  schemes +=
      "laplacianSchemes { default Gauss linear limited corrected 0.5; }\n"
      "interpolationSchemes { default linear; }\nsnGradSchemes { default limited corrected 0.5; }\n"
      "wallDist { method meshWave; }\n";
  put(sys / "fvSchemes", schemes);

  std::string solution = header("dictionary", "fvSolution", "system");
  solution +=
      "solvers\n{\n    p { solver GAMG; smoother GaussSeidel; tolerance 1e-7; relTol " +
      n(s.p_rel_tol) +
      "; }\n"
      "    pFinal { $p; relTol 0; }\n"
      "    \"(U|k|epsilon)\" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-7; "
      "relTol 0.1; }\n"
      "    \"(U|k|epsilon)Final\" { $U; relTol 0; }\n";
  if (s.potential_init)
    solution += "    Phi { solver GAMG; smoother DIC; tolerance 1e-6; relTol 0.01; }\n";
  solution += "}\n";
  if (s.potential_init) solution += "potentialFlow\n{\n    nNonOrthogonalCorrectors 2;\n}\n";
  if (steady) {
    solution += "SIMPLE\n{\n    nNonOrthogonalCorrectors 0;\n    consistent yes;\n";
    if (!monitored) {
      solution += "    residualControl\n    {\n        p " + n(s.residual) + ";\n        U " +
                  n(s.residual) + ";\n        \"(k|epsilon)\" " + n(s.residual) + ";\n    }\n";
    }
    solution += "}\nrelaxationFactors\n{\n    equations { U " + n(s.relax_u) + "; \".*\" " +
                n(s.relax_turbulence) + "; }\n}\n";
  } else {
    solution +=
        "PIMPLE\n{\n    nOuterCorrectors 1;\n    nCorrectors 2;\n    nNonOrthogonalCorrectors "
        "0;\n}\n";
  }
  put(sys / "fvSolution", solution);

  std::string decompose = header("dictionary", "decomposeParDict", "system");
  decompose += "numberOfSubdomains " + std::to_string(std::max(1, s.processors)) +
               ";\nmethod simple;\nsimpleCoeffs\n{\n    n (" +
               std::to_string(std::max(1, s.processors)) + " 1 1);\n    delta 0.001;\n}\n";
  put(sys / "decomposeParDict", decompose);
}

void write_openfoam_case(const FoamCaseSpec& s) {
  if (s.inlet == s.outlet)
    throw Error("inlet and outlet must be different surfaces, both are " + s.inlet);
  fs::path dir = s.case_dir;
  fs::create_directories(dir / "constant" / "triSurface");
  fs::copy_file(s.stl, dir / "constant" / "triSurface" / s.stl.filename(),
                fs::copy_options::overwrite_existing);
  if (s.wall_band > 0) {
    if (!fs::exists(s.band_stl))
      throw Error(s.band_stl.string() +
                  ": missing; the wall band refines around it (run autogdm stl)");
    fs::copy_file(s.band_stl, dir / "constant" / "triSurface" / s.band_stl.filename(),
                  fs::copy_options::overwrite_existing);
  }
  put(dir / "system" / "blockMeshDict", block_mesh(s));
  put(dir / "system" / "snappyHexMeshDict", snappy(s));
  put(dir / "system" / "surfaceFeatureExtractDict", feature_extract(s));
  write_solver_dictionaries(s);
  put(dir / "constant" / "transportProperties",
      header("dictionary", "transportProperties", "constant") +
          "transportModel  Newtonian;\n\nnu              " + n(s.nu) + ";\n");
  put(dir / "constant" / "turbulenceProperties",
      header("dictionary", "turbulenceProperties", "constant") +
          "simulationType RAS;\n\nRAS\n{\n    RASModel        kEpsilon;\n    turbulence      on;\n "
          "   printCoeffs     off;\n}\n");
  std::string k = n(s.k_inlet), eps = n(s.epsilon_inlet);
  // OpenFOAM's patch normals point out of the domain: a negative refValue blows air in.
  put(dir / "0" / "U",
      field("volVectorField", "U", "[0 1 -1 0 0 0 0]", "uniform (0 0 0)", "type noSlip;",
            "type surfaceNormalFixedValue; refValue uniform " + n(-s.inlet_speed) + ";",
            "type inletOutlet; inletValue uniform (0 0 0); value uniform (0 0 0);", s));
  put(dir / "0" / "p",
      field("volScalarField", "p", "[0 2 -2 0 0 0 0]", "uniform 0", "type zeroGradient;",
            "type zeroGradient;", "type fixedValue; value uniform 0;", s));
  put(dir / "0" / "k",
      field("volScalarField", "k", "[0 2 -2 0 0 0 0]", "uniform " + k,
            "type kqRWallFunction; value uniform " + k + ";",
            "type fixedValue; value uniform " + k + ";",
            "type inletOutlet; inletValue uniform " + k + "; value uniform " + k + ";", s));
  put(dir / "0" / "epsilon",
      field("volScalarField", "epsilon", "[0 2 -3 0 0 0 0]", "uniform " + eps,
            "type epsilonWallFunction; value uniform " + eps + ";",
            "type fixedValue; value uniform " + eps + ";",
            "type inletOutlet; inletValue uniform " + eps + "; value uniform " + eps + ";", s));
  put(dir / "0" / "nut",
      field("volScalarField", "nut", "[0 2 -1 0 0 0 0]", "uniform 0",
            "type nutkWallFunction; value uniform 0;", "type calculated; value uniform 0;",
            "type calculated; value uniform 0;", s));
  put(dir / "README",
      "An OpenFOAM v1912 case written by autogdm. By hand (WM_PROJECT_DIR=/usr/share/openfoam):\n"
      "  blockMesh && surfaceFeatureExtract && snappyHexMesh -overwrite && checkMesh && " +
          s.solver +
          "\n"
          "Inlet: " +
          s.inlet + " (" + n(s.inlet_speed) + " m/s in), outlet: " + s.outlet +
          ", all other surfaces walls.\n");
}

Json FoamCaseSpec::to_json() const {
  auto v3 = [](const std::array<double, 3>& a) { return Json::array({a[0], a[1], a[2]}); };
  return {{"backend", "openfoam"},
          {"stl", stl.filename().string()},
          {"patches", patches},
          {"inlet", inlet},
          {"outlet", outlet},
          {"inlet_speed", inlet_speed},
          {"k_inlet", k_inlet},
          {"epsilon_inlet", epsilon_inlet},
          {"box_min", v3(box_min)},
          {"box_max", v3(box_max)},
          {"background_cell", background_cell},
          {"surface_level", surface_level},
          {"floor_level", floor_level},
          {"cells_between_levels", cells_between_levels},
          {"wall_band", wall_band},
          {"band_stl", wall_band > 0 ? band_stl.filename().string() : std::string()},
          {"snap", snap},
          {"exact_castellation", exact_castellation},
          {"location_in_mesh", v3(location_in_mesh)},
          {"nu", nu}};
}

FoamCaseSpec FoamCaseSpec::from_json(const Json& j, const fs::path& environment) {
  FoamCaseSpec s;
  auto v3 = [](const Json& a) {
    return std::array<double, 3>{a.at(0).get<double>(), a.at(1).get<double>(),
                                 a.at(2).get<double>()};
  };
  try {
    if (j.value("backend", "") != "openfoam")
      throw Error("not an OpenFOAM case description (backend " + j.value("backend", "?") + ")");
    s.stl = environment / j.at("stl").get<std::string>();
    s.patches = j.at("patches").get<std::vector<std::string>>();
    s.inlet = j.at("inlet").get<std::string>();
    s.outlet = j.at("outlet").get<std::string>();
    s.inlet_speed = j.at("inlet_speed").get<double>();
    s.k_inlet = j.at("k_inlet").get<double>();
    s.epsilon_inlet = j.at("epsilon_inlet").get<double>();
    s.box_min = v3(j.at("box_min"));
    s.box_max = v3(j.at("box_max"));
    s.background_cell = j.at("background_cell").get<double>();
    s.surface_level = j.at("surface_level").get<int>();
    s.floor_level = j.at("floor_level").get<int>();
    s.cells_between_levels = j.at("cells_between_levels").get<int>();
    s.wall_band = j.value("wall_band", 0.0);  // absent in records before 2026-12-22
    if (s.wall_band > 0) s.band_stl = environment / j.at("band_stl").get<std::string>();
    s.snap = j.at("snap").get<bool>();
    s.exact_castellation = j.at("exact_castellation").get<bool>();
    s.location_in_mesh = v3(j.at("location_in_mesh"));
    s.nu = j.at("nu").get<double>();
  } catch (const Json::exception& e) {
    throw Error(std::string("damaged OpenFOAM case description: ") + e.what());
  }
  return s;
}

}  // namespace autogdm
