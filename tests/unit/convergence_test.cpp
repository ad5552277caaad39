// The solve's convergence verdict on synthetic field histories, and the case stage's opening
// geometry on small plans.
#include "convergence.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "autogdm/formats/error.hpp"
#include "openfoam_backend.hpp"
#include "openings.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

constexpr size_t kCells = 50;

// A field u = base + amplitude * pattern, the pattern fixed in space.
std::vector<float> field(double base, double amplitude) {
  std::vector<float> f(3 * kCells);
  for (size_t c = 0; c < kCells; ++c) {
    f[3 * c] = float(base + amplitude * std::sin(0.3 * double(c)));
    f[3 * c + 1] = float(0.5 * base + amplitude * std::cos(0.7 * double(c)));
    f[3 * c + 2] = 0.0f;
  }
  return f;
}

std::map<std::string, double> residuals(double r) {
  return {{"p", r}, {"Ux", r}, {"Uy", r}, {"Uz", 10 * r}, {"k", r}, {"epsilon", r}};
}

ConvergenceSettings settings() {
  ConvergenceSettings s;
  s.max_iterations = 1000;
  return s;
}

}  // namespace

TEST(Convergence, DecayingChangeWithLowResidualsConverges) {
  ConvergenceMonitor m(settings(), std::vector<uint8_t>(kCells, 1));
  bool stop = false;
  int it = 0;
  // The distance to the final field halves every 25 iterations.
  while (!stop && it < 1000) {
    it += 25;
    double a = 0.5 * std::pow(0.5, it / 25.0);
    stop = m.add(it, field(1.0, a), residuals(1e-2 * std::pow(0.5, it / 25.0)));
  }
  EXPECT_EQ(m.state(), "converged");
  Json j = m.to_json();
  EXPECT_LT(j["field_change"].get<double>(), 0.005);
  EXPECT_LT(it, 300);
  // Uz is not a gate: it stayed 10 x above the others.
  EXPECT_GT(j["residuals"]["Uz"].get<double>(), j["residuals"]["p"].get<double>());
}

TEST(Convergence, ForcedHighFieldChangeIsNeverConverged) {
  // Residuals far below the gate, but the field keeps moving by a few percent: not converged.
  ConvergenceSettings s = settings();
  s.average_unsteady = true;
  ConvergenceMonitor m(s, std::vector<uint8_t>(kCells, 1));
  for (int it = 25; it <= 1000; it += 25) {
    if (m.add(it, field(1.0 + 0.002 * it, 0.3), residuals(1e-6))) break;
  }
  m.finish();
  EXPECT_NE(m.state(), "converged");
  // A steady drift never shrinks: it is called unsteady and averaged, never solved.
  EXPECT_EQ(m.state(), "unsteady");
  EXPECT_EQ(m.to_json()["unsteady"]["action"], "averaged");
}

TEST(Convergence, AFlowFlappingWithTheWindowsPeriodIsNotStill) {
  // u(n) = u(n - 50) exactly, but half a period apart the fields differ by 40 %.
  ConvergenceMonitor m(settings(), std::vector<uint8_t>(kCells, 1));
  for (int it = 25; it <= 1000; it += 25) {
    double phase = (it / 25) % 2 ? 1.0 : -1.0;
    if (m.add(it, field(1.0, 0.2 * phase), residuals(1e-6))) break;
  }
  EXPECT_NE(m.state(), "converged");
  EXPECT_GT(m.to_json()["history"][2]["field_change"].get<double>(), 0.1);
}

TEST(Convergence, SmallChangeButHighResidualsIsCapped) {
  ConvergenceSettings s = settings();
  s.max_iterations = 200;
  ConvergenceMonitor m(s, std::vector<uint8_t>(kCells, 1));
  for (int it = 25; it <= 200; it += 25) EXPECT_FALSE(m.add(it, field(1.0, 0.3), residuals(5e-3)));
  m.finish();
  EXPECT_EQ(m.state(), "capped");
  EXPECT_EQ(m.result(), field(1.0, 0.3));
}

TEST(Convergence, OscillationIsAveragedToItsMean) {
  ConvergenceSettings s = settings();
  ConvergenceMonitor m(s, std::vector<uint8_t>(kCells, 1));
  int it = 0;
  bool stop = false;
  // A flow flapping between two states with a 100-iteration period.
  while (!stop && it < 1000) {
    it += 25;
    double phase = std::sin(2 * M_PI * it / 100.0 + 0.4);
    stop = m.add(it, field(1.0, 0.2 * phase), residuals(3e-3));
  }
  ASSERT_TRUE(stop);
  EXPECT_EQ(m.state(), "unsteady");
  Json u = m.to_json()["unsteady"];
  EXPECT_GE(u["detected_at"].get<int>(), s.unsteady_after);
  EXPECT_EQ(u["snapshots"].get<int>(), s.average_iterations / s.check_every);
  // The window opens with the two checks that gave the verdict; only the rest of it is run.
  int detected = u["detected_at"].get<int>();
  EXPECT_EQ(u["averaged_iterations"][0].get<int>(), detected - s.check_every);
  EXPECT_EQ(m.iterations(), detected - 2 * s.check_every + s.average_iterations);
  // The mean of whole periods is the base field, far closer than any snapshot.
  std::vector<float> base = field(1.0, 0.0), mean = m.result();
  double err = 0, norm = 0;
  for (size_t i = 0; i < base.size(); ++i) {
    err += (mean[i] - base[i]) * double(mean[i] - base[i]);
    norm += double(base[i]) * base[i];
  }
  EXPECT_LT(std::sqrt(err / norm), 0.05);
}

TEST(Convergence, SolidCellsDoNotCountAndSettingsAreChecked) {
  std::vector<uint8_t> mask(kCells, 1);
  for (size_t c = 0; c < kCells / 2; ++c) mask[c] = 0;
  ConvergenceMonitor m(settings(), mask);
  std::vector<float> a = field(1.0, 0.0), b = a;
  for (size_t c = 0; c < kCells / 2; ++c) b[3 * c] += 100.0f;  // only solid cells change
  m.add(25, a, residuals(1e-5));
  m.add(50, a, residuals(1e-5));
  EXPECT_TRUE(m.add(75, b, residuals(1e-5)));
  EXPECT_EQ(m.state(), "converged");
  EXPECT_TRUE(has(error_of([&] { m.add(125, std::vector<float>(3), residuals(1e-5)); }),
                  "a field of 1 cells"));
  ConvergenceSettings bad = settings();
  bad.window = 40;
  EXPECT_TRUE(has(error_of([&] { ConvergenceMonitor(bad, mask); }), "multiple of the check"));
}

TEST(OpenFoamEnvironment, MallocTunablesKeepTheHeapAndLetTheUsersSettingWin) {
  std::string ours = openfoam_malloc_tunables(nullptr);
  EXPECT_EQ(ours, openfoam_malloc_tunables(""));
  EXPECT_TRUE(has(ours, "glibc.malloc.trim_threshold=1073741824")) << ours;
  EXPECT_TRUE(has(ours, "glibc.malloc.mmap_threshold=268435456")) << ours;
  // glibc reads the list in order, a later setting of the same tunable replacing an earlier one.
  std::string mixed = openfoam_malloc_tunables("glibc.malloc.trim_threshold=0");
  EXPECT_EQ(mixed, ours + ":glibc.malloc.trim_threshold=0");
}

TEST(ResidualLog, ReadsFirstInitialResidualPerFieldAndKnowsWhatIsWritten) {
  std::string log =
      "Starting time loop\n\nTime = 1\n\nsmoothSolver:  Solving for Ux, Initial residual = 1, "
      "Final residual = 0.05, No Iterations 1\nGAMG:  Solving for p, Initial residual = 0.5, "
      "Final residual = 0.01, No Iterations 3\nGAMG:  Solving for p, Initial residual = 0.1, "
      "Final residual = 0.01, No Iterations 2\nExecutionTime = 0.1 s\n\nTime = 2\n\n"
      "smoothSolver:  Solving for Ux, Initial residual = 0.25, Final residual = 0.01, No "
      "Iterations 1\n";
  ResidualLog r;
  r.update(log);
  EXPECT_EQ(r.at(1).at("p"), 0.5);  // the first p solve of the iteration
  EXPECT_EQ(r.at(1).at("Ux"), 1.0);
  EXPECT_EQ(r.last_complete(), 0);  // iteration 2 has not reached its pressure solve
  log += "GAMG:  Solving for p, Initial residual = 0.2, Final residual = 0.01, No Iterations 2\n";
  r.update(log);
  EXPECT_EQ(r.last_complete(), 1);
  EXPECT_TRUE(r.at(2).empty());
  log += "ExecutionTime = 0.2 s\n\nEnd\n";
  r.update(log, true);
  EXPECT_EQ(r.last_complete(), 2);
  EXPECT_EQ(r.at(2).at("p"), 0.2);
}

TEST(Openings, NarrowestPassageIsTheDoor) {
  // Two 10 x 10 rooms side by side, a wall at x = 10 with a door of 3 cells.
  OccupancyGrid plan(21, 10, 255);
  for (int y = 0; y < 10; ++y) plan.at(10, y) = 0;
  for (int y = 4; y < 7; ++y) plan.at(10, y) = 255;
  double cell = 0.1;
  Json left = {{"from", {0.0, 0.0}}, {"to", {0.0, 1.0}}, {"outward_normal", {-1.0, 0.0, 0.0}}};
  Json right = {{"from", {2.1, 1.0}}, {"to", {2.1, 0.0}}, {"outward_normal", {1.0, 0.0, 0.0}}};
  Json bottom_left = {
      {"from", {0.0, 0.0}}, {"to", {0.4, 0.0}}, {"outward_normal", {0.0, -1.0, 0.0}}};
  auto a = cells_along(plan, cell, left), b = cells_along(plan, cell, right);
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(narrowest_passage_cells(plan, a, b), 3);
  // Within one room the shorter surface is the limit.
  EXPECT_EQ(narrowest_passage_cells(plan, cells_along(plan, cell, bottom_left), a), 4);
  // A closed door: not connected.
  for (int y = 4; y < 7; ++y) plan.at(10, y) = 0;
  EXPECT_EQ(narrowest_passage_cells(plan, a, b), 0);
  // The outer walls are on the envelope; the partition's face is not.
  EXPECT_TRUE(on_envelope(plan, cell, left));
  Json partition = {{"from", {1.0, 0.0}}, {"to", {1.0, 1.0}}, {"outward_normal", {1.0, 0.0, 0.0}}};
  EXPECT_FALSE(on_envelope(plan, cell, partition));
}

}  // namespace autogdm
