#include "disperse_stage.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "autogdm/pipeline/parallel.hpp"
#include "autogdm/pipeline/random.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "filament_engine.hpp"
#include "source_placement.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// How many sources a --sources value names (random:N counts N), without placing them; a value
// place_sources would refuse counts 1 here and is refused there, naming itself.
double source_count(const std::string& spec) {
  double n = 0;
  size_t start = 0;
  while (start <= spec.size()) {
    size_t end = spec.find(';', start);
    if (end == std::string::npos) end = spec.size();
    std::string part = spec.substr(start, end - start);
    if (part.rfind("random:", 0) == 0) {
      char* stop = nullptr;
      double k = std::strtod(part.c_str() + 7, &stop);
      n += (stop && *stop == '\0' && k >= 1) ? k : 1;
    } else if (!part.empty()) {
      n += 1;
    }
    start = end + 1;
  }
  return std::max(1.0, n);
}

// Specific gravity (density relative to air) of gases users ask for.
const std::map<std::string, double>& gases() {
  static const std::map<std::string, double> table = {
      {"ethanol", 1.59},    {"methane", 0.554},       {"acetone", 2.00}, {"ammonia", 0.597},
      {"hydrogen", 0.0696}, {"carbon_dioxide", 1.52}, {"propane", 1.55}, {"nitrogen", 0.967}};
  return table;
}

// Every option of the stage, typed (bound in bind()).
struct DisperseSettings {
  std::string dir{};
  long long seed{};
  double dt{};
  double sim_time{};
  double save_dt{};
  DoubleRange filaments_per_s{};
  bool poisson_release{};
  double ppm0{};
  double sigma0_cm{};
  double gamma_cm2_per_s{};
  double diffusivity{};
  double cutoff_sigmas{};
  double temperature_k{};
  double pressure_atm{};
  std::string gas{};
  bool buoyancy{};
  double buoyancy_time_s{};
  std::string wind_interpolation{};
  bool wind_loop{};
  long long wind_loop_from{};
  std::string sources{};
  double source_height{};
  double source_clearance{};
  long long threads{};
  long long zstd_level{};
  bool unrecorded_wind{};
};

void bind(OptionBinding<DisperseSettings>& b) {
  b.add({"dir", "environment folder holding wind.h5", std::string(), true, true, false},
        &DisperseSettings::dir);
  b.add({"seed", "random seed (release, noise, random sources)", 1LL}, &DisperseSettings::seed,
        Bounds::any());
  b.add(
      {"dt", "time step in seconds (sub-stepped so an advective move stays within one cell)", 0.1},
      &DisperseSettings::dt, Bounds::above(0).at_most(10));
  b.add({"sim_time", "simulated seconds", 70.0}, &DisperseSettings::sim_time,
        Bounds::above(0).at_most(100000));
  b.add({"save_dt", "seconds between concentration frames (a whole number of steps)", 1.0},
        &DisperseSettings::save_dt, Bounds::above(0).at_most(100000));
  b.add({"filaments_per_s", "release rate; MIN:MAX draws one rate per run (AutoGDM)",
         DoubleRange{100, 100}},
        &DisperseSettings::filaments_per_s, Bounds::above(0).at_most(100000));
  b.add({"poisson_release", "random filament count per step (Poisson) instead of a steady rate",
         false},
        &DisperseSettings::poisson_release);
  b.add({"ppm0", "concentration at a new filament's centre, ppm", 100.0}, &DisperseSettings::ppm0,
        Bounds::above(0).at_most(1000000));
  b.add({"sigma0_cm", "initial filament width in cm", 10.0}, &DisperseSettings::sigma0_cm,
        Bounds::above(0).at_most(1000));
  b.add({"gamma_cm2_per_s", "growth of sigma^2 in cm^2 per second", 10.0},
        &DisperseSettings::gamma_cm2_per_s, Bounds::at_least(0).at_most(10000));
  b.add({"diffusivity",
         "turbulent diffusivity K in m^2/s: random walk of std sqrt(2 K dt) per axis; "
         "GADEN's noise_std s at its dt d maps to K = (10 s)^2 d / 2 (0.002 for 0.02, 0.1 s)",
         0.002},
        &DisperseSettings::diffusivity, Bounds::at_least(0).at_most(10));
  b.add({"cutoff_sigmas", "a filament adds only within this many sigma per axis", 3.0},
        &DisperseSettings::cutoff_sigmas, Bounds::above(0).at_most(10));
  b.add({"temperature_k", "air temperature", 298.0}, &DisperseSettings::temperature_k,
        Bounds::above(0).at_most(1000));
  b.add({"pressure_atm", "air pressure", 1.0}, &DisperseSettings::pressure_atm,
        Bounds::above(0).at_most(100));
  b.add({"gas", "ethanol, methane, acetone, ammonia, hydrogen, carbon_dioxide, propane, nitrogen",
         std::string("ethanol")},
        &DisperseSettings::gas);
  b.add({"buoyancy",
         "vertical drift from the gas's density (off, as the GADEN 2.x runs of AutoGDM)", false},
        &DisperseSettings::buoyancy);
  b.add(
      {"buoyancy_time_s", "buoyancy: time over which reduced gravity accelerates a filament", 1.0},
      &DisperseSettings::buoyancy_time_s, Bounds::above(0).at_most(10000));
  b.add({"wind_interpolation", "trilinear, or nearest (GADEN's lookup)", std::string("trilinear")},
        &DisperseSettings::wind_interpolation);
  b.add({"wind_loop", "a time-varying wind loops (else holds its last frame)", true},
        &DisperseSettings::wind_loop);
  b.add({"wind_loop_from",
         "the frame a looping wind goes back to after its last (GADEN's loop_from_step; 0: the "
         "whole sequence)",
         0LL},
        &DisperseSettings::wind_loop_from, Bounds::at_least(0).at_most(1000000));
  b.add(
      {"sources", "random, random:N, or ;-separated point:x,y,z sphere:x,y,z,r box:x,y,z,sx,sy,sz",
       std::string("random")},
      &DisperseSettings::sources);
  b.add({"source_height", "random sources: height in metres", 0.5},
        &DisperseSettings::source_height, Bounds::at_least(0).at_most(50));
  b.add({"source_clearance", "random sources: least horizontal distance to a wall, metres", 0.3},
        &DisperseSettings::source_clearance, Bounds::at_least(0).at_most(100));
  b.add({"threads", "worker threads; 0 = all cores (results are the same for any count)", 0LL,
         false, false, false},
        &DisperseSettings::threads, Bounds::at_least(0).at_most(1024));
  b.add({"zstd_level", "compression level of gas.h5", 3LL}, &DisperseSettings::zstd_level,
        Bounds::at_least(1).at_most(22));
  b.add({"unrecorded_wind",
         "use a wind.h5 that no solve or import record in env.json vouches for (a wind field "
         "from another solver, put there by hand); gas.h5's provenance says so",
         false, false, false, false},
        &DisperseSettings::unrecorded_wind);
}

void declare(OptionSet& o) {
  OptionBinding<DisperseSettings>::declare(o, bind);
}

void resolve(OptionSet& o) {
  const DisperseSettings args = OptionBinding<DisperseSettings>::read(o, bind);
  if (!gases().count(args.gas)) {
    throw Error("--gas '" + args.gas +
                "' is unknown; known: ethanol, methane, acetone, ammonia, "
                "hydrogen, carbon_dioxide, propane, nitrogen");
  }
  const std::string& interpolation = args.wind_interpolation;
  if (interpolation != "trilinear" && interpolation != "nearest") {
    throw Error("--wind-interpolation must be trilinear or nearest, not '" + interpolation + "'");
  }
  double dt = args.dt, save = args.save_dt, sim = args.sim_time;
  double ratio = save / dt;
  if (std::abs(ratio - std::round(ratio)) > 1e-6 || ratio < 1) {
    throw Error("--save-dt " + format_number(save) + " s must be a whole number of --dt " +
                format_number(dt) + " s");
  }
  // Filaments are held in memory (about 40 bytes each) and rendered every frame; each source
  // releases at the rate, so the bound is on the product of the three.
  double most = args.filaments_per_s.max;
  const double sources = source_count(args.sources);
  const std::string per = sources > 1 ? " from " + format_significant(sources, 3) + " sources" : "";
  if (!(most * sim * sources <= 5e7))
    throw Error("--filaments-per-s " + format_number(most) + " for --sim-time " +
                format_number(sim) + " s" + per + " would release " +
                format_significant(most * sim * sources, 3) + " filaments; at most 5e7 fit a run");
  // A run that releases nothing writes a gas.h5 of zeros that says nothing.
  if (!(most * sim * sources >= 1))
    throw Error("--filaments-per-s " + format_number(most) + " for --sim-time " +
                format_number(sim) + " s" + per + " would release " +
                format_significant(most * sim * sources, 3) +
                " filaments: less than one, an empty plume; refused (the previous gas.h5 is kept)");
}

}  // namespace

size_t wind_frame_index(const std::vector<double>& times, double t, bool loop, size_t loop_from) {
  if (times.size() <= 1) return 0;
  // The dispersion's own time: frame k blows over [k, k + 1) intervals from its start, whatever
  // time the CFD gave the first frame (a transient's frames begin after its spin-up; GADEN reads
  // snapshot floor(t / windTime_step)). Winds whose first frame is at 0 are unchanged by this;
  // before 2026-12-25 a wind starting at T held its first frame for T more seconds.
  double local = t;
  const double step = times[1] - times.front(), span = times.back() - times.front();
  if (loop && span > 0) {
    const double period = span + step;
    if (loop_from == 0) {
      local = std::fmod(local, period);
    } else if (local >= period) {  // after the first pass: loop_from .. the last, again and again
      const double from = times[loop_from] - times.front();
      local = from + std::fmod(local - period, period - from);
    }
  }
  size_t k = size_t(std::upper_bound(times.begin(), times.end(), times.front() + local + 1e-9) -
                    times.begin());
  return k == 0 ? 0 : k - 1;
}

namespace {

// The wind grid must be the environment's grid when env.json describes one.
void check_against_environment(const fs::path& dir, const FieldMetadata& wind) {
  EnvironmentRecord env = EnvironmentRecord::read(dir);
  if (!env.grid()) return;
  int width = env.grid()->width, height = env.grid()->height;
  double cell = env.grid()->cell;
  if (wind.grid.nx != width || wind.grid.ny != height || std::abs(wind.grid.cell - cell) > 1e-9) {
    throw Error((dir / "wind.h5").string() + ": grid " + std::to_string(wind.grid.nx) + " x " +
                std::to_string(wind.grid.ny) + " cells of " + format_number(wind.grid.cell) +
                " m does not match the environment's occupancy, " + std::to_string(width) + " x " +
                std::to_string(height) + " cells of " + format_number(cell) + " m (env.json)");
  }
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  const DisperseSettings args = OptionBinding<DisperseSettings>::read(o, bind);
  fs::path wind_path = dir / "wind.h5";
  // A missing or wiped record is no reason to skip the input check: the wind must be what a
  // solve or an import wrote (check_inputs_against_record has compared its SHA-256), or the user
  // says it comes from elsewhere.
  const std::string wind_writer = recorded_writer(dir, "wind.h5", "disperse");
  if (wind_writer.empty() && fs::exists(wind_path) && !args.unrecorded_wind)
    throw Error(wind_path.string() + ": nothing in " + (dir / kEnvFileName).string() +
                (fs::exists(dir / kEnvFileName) ? "" : " (missing)") +
                " vouches for it: no solve or import record lists it; run `autogdm solve " +
                dir.string() + "` to make it, or pass --unrecorded-wind to disperse a wind field " +
                "from another solver as it is (gas.h5's provenance then says so)");
  FieldFile wind(wind_path);
  if (wind.meta().kind != FieldKind::kWind)
    throw Error(wind_path.string() + ": is a gas file, not a wind file");
  check_against_environment(dir, wind.meta());
  {  // grid cells x frames: the gas.h5 this run would write, before compression
    const double frames = std::floor(args.sim_time / args.save_dt + 1e-9) + 1;
    const double cells = double(wind.meta().grid.cells());
    if (!(cells * frames <= 2.5e10))
      throw Error("--sim-time " + format_number(args.sim_time) + " s / --save-dt " +
                  format_number(args.save_dt) + " s = " + format_significant(frames, 3) +
                  " frames of the " + format_significant(cells, 3) + " cells of " +
                  wind_path.string() + " would be " +
                  format_significant(cells * frames * 4 / 1e9, 3) +
                  " GB of concentration before compression, more than the 100 GB a gas.h5 may "
                  "hold; give a longer --save-dt or a shorter --sim-time");
  }
  std::vector<std::vector<float>> wind_frames;
  double max_speed = 0;
  for (size_t k = 0; k < wind.frame_count(); ++k) {
    std::vector<float> frame = wind.read_frame(k);
    for (size_t c = 0; c < frame.size(); c += 3) {
      if (!std::isfinite(frame[c]) || !std::isfinite(frame[c + 1]) ||
          !std::isfinite(frame[c + 2])) {
        size_t cell = c / 3;
        throw Error(wind_path.string() + ": frame " + std::to_string(k) +
                    " has a non-finite velocity at cell (x " +
                    std::to_string(cell % wind.meta().grid.nx) + ", y " +
                    std::to_string(cell / wind.meta().grid.nx % wind.meta().grid.ny) + ", z " +
                    std::to_string(cell / wind.meta().grid.nx / wind.meta().grid.ny) + ")");
      }
      max_speed = std::max(
          max_speed, std::sqrt(double(frame[c]) * frame[c] + double(frame[c + 1]) * frame[c + 1] +
                               double(frame[c + 2]) * frame[c + 2]));
    }
    wind_frames.push_back(std::move(frame));
  }

  uint64_t seed = uint64_t(args.seed);
  FilamentParams p;
  p.dt_s = args.dt;
  p.ppm0 = args.ppm0;
  p.sigma0_cm = args.sigma0_cm;
  p.gamma_cm2_per_s = args.gamma_cm2_per_s;
  p.diffusivity_m2_per_s = args.diffusivity;
  p.cutoff_sigmas = args.cutoff_sigmas;
  p.temperature_k = args.temperature_k;
  p.pressure_atm = args.pressure_atm;
  p.trilinear_wind = args.wind_interpolation == "trilinear";
  p.buoyancy = args.buoyancy;
  p.specific_gravity = gases().at(args.gas);
  p.buoyancy_time_s = args.buoyancy_time_s;
  p.seed = seed;
  p.threads = args.threads > 0 ? int(args.threads) : default_threads();

  DoubleRange rates = args.filaments_per_s;
  Rng rate_rng(mix_seed(seed, 0x7a7e));
  double rate = rates.min == rates.max ? rates.min : rate_rng.uniform(rates.min, rates.max);
  std::vector<GasSource> shapes =
      place_sources(args.sources, wind.meta(), args.source_height, args.source_clearance, seed);
  std::vector<ReleaseSource> sources;
  for (const GasSource& s : shapes) sources.push_back({s, rate, args.poisson_release});

  FilamentEngine engine(wind.meta(), p, sources);
  engine.plan_substeps(max_speed);
  if (engine.substeps() > 1) {
    log.info("dt " + format_number(p.dt_s) + " s moves up to " +
             format_significant(max_speed * p.dt_s, 3) + " m at the largest wind speed " +
             format_significant(max_speed, 3) + " m/s: each step is split into " +
             std::to_string(engine.substeps()) + " substeps so no advective move passes one cell");
  }

  FieldMetadata meta = wind.meta();
  meta.kind = FieldKind::kGas;
  meta.gas = args.gas;
  meta.sources = shapes;
  meta.release = {{"filaments_per_s", rate},
                  {"poisson_release", args.poisson_release},
                  {"ppm0", p.ppm0},
                  {"sigma0_cm", p.sigma0_cm},
                  {"gamma_cm2_per_s", p.gamma_cm2_per_s},
                  {"diffusivity_m2_per_s", p.diffusivity_m2_per_s},
                  {"cutoff_sigmas", p.cutoff_sigmas},
                  {"moles_per_filament", engine.moles_per_filament()},
                  {"dt_s", p.dt_s},
                  {"substeps", engine.substeps()},
                  {"buoyancy", p.buoyancy},
                  {"specific_gravity", p.specific_gravity}};
  Json env = EnvironmentRecord::read(dir).json();
  meta.provenance = {{"environment", env.value("stages", Json::object())},
                     {"wind", wind.meta().provenance},

                     {"disperse", o.to_json()},
                     {"tool", env.value("tool", Json::object())}};
  if (wind_writer.empty())
    meta.provenance["wind_unrecorded"] =
        "wind.h5 was vouched for by no record in env.json; used as it is (--unrecorded-wind)";

  double sim_time = args.sim_time;
  long long steps = std::llround(sim_time / p.dt_s);
  long long per_save = std::llround(args.save_dt / p.dt_s);
  const std::vector<double>& wind_times = wind.times();
  if (size_t(args.wind_loop_from) >= wind_frames.size() && args.wind_loop_from > 0)
    throw Error("--wind-loop-from " + std::to_string(args.wind_loop_from) + ": " +
                wind_path.string() + " holds " + std::to_string(wind_frames.size()) +
                " frame(s), numbered from 0");
  auto wind_frame_at = [&](double t) -> const std::vector<float>& {
    return wind_frames[wind_frame_index(wind_times, t, args.wind_loop,
                                        size_t(args.wind_loop_from))];
  };

  // With more than one thread, frames are compressed and written on a thread of their own while
  // the filaments move on; one thread does it all itself.
  QueuedFieldWriter writer(dir / "gas.h5", meta, int(args.zstd_level), p.threads > 1);
  auto start = std::chrono::steady_clock::now();
  double render_s = 0;
  writer.append_frame(0, engine.render());
  for (long long s = 1; s <= steps; ++s) {
    engine.step(wind_frame_at(engine.time_s()));
    if (s % per_save == 0) {
      auto render_start = std::chrono::steady_clock::now();
      std::vector<float> frame = writer.spare_buffer();
      engine.render(frame);
      render_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - render_start).count();
      writer.append_frame(double(s) * p.dt_s, std::move(frame));
      double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if ((s / per_save) % 10 == 0 || s == steps) {
        log.info("t = " + format_significant(double(s) * p.dt_s, 4) + " / " +
                 format_significant(sim_time, 4) + " s, " + std::to_string(engine.counts().alive) +
                 " filaments, ETA " +
                 format_significant(elapsed * double(steps - s) / double(s), 2) + " s");
      }
    }
  }
  const FilamentCounts& c = engine.counts();
  if (c.released == 0)
    throw Error("released no filament in " + format_number(sim_time) + " s (--filaments-per-s " +
                format_number(rate) + "): an empty plume says nothing; refused, the previous " +
                (dir / "gas.h5").string() + " is kept");
  writer.finish();
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  log.info(
      "released " + std::to_string(c.released) + " filaments, " +
      std::to_string(c.removed_at_outlet) + " left through outlets, " + std::to_string(c.alive) +
      " alive; " + std::to_string(writer.frames()) + " frames; " +
      format_significant(double(c.filament_steps) / std::max(elapsed - render_s, 1e-9) / 1e6, 3) +
      " M filament-steps/s on " + std::to_string(p.threads) + " threads");
  return {{"released", c.released},
          {"removed_at_outlet", c.removed_at_outlet},
          {"alive_at_end", c.alive},
          {"frames", writer.frames()},
          {"filaments_per_s", rate},
          {"substeps", engine.substeps()},
          {"max_wind_speed", max_speed},
          {"source_count", shapes.size()},
          {"source_positions", [&] {
             Json list = Json::array();
             for (const GasSource& s : shapes) list.push_back(s.position);
             return list;
           }()}};
}

}  // namespace

const Stage& disperse_stage() {
  static const Stage stage{"disperse",
                           "autogdm disperse: release gas filaments into wind.h5 and write "
                           "concentration frames to gas.h5",
                           "dir",
                           declare,
                           resolve,
                           [](const OptionSet&) { return std::vector<fs::path>{"wind.h5"}; },
                           {"gas.h5", "gas.xdmf"},
                           run};
  return stage;
}

}  // namespace autogdm
