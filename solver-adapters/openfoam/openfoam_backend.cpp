#include "openfoam_backend.hpp"

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <regex>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "foam_fields.hpp"
#include "process.hpp"

namespace autogdm {
namespace fs = std::filesystem;

void ResidualLog::update(const std::string& text, bool finished) {
  static const std::regex solving("Solving for ([A-Za-z]+), Initial residual = ([-+0-9.eE]+|nan)");
  for (;;) {
    size_t start = text.find("\nTime = ", parsed_);
    if (start == std::string::npos) return;
    size_t next = text.find("\nTime = ", start + 1);
    std::string block =
        text.substr(start, next == std::string::npos ? std::string::npos : next - start);
    int iteration = std::atoi(block.c_str() + 8);
    bool has_p = block.find("Solving for p") != std::string::npos;
    if (next == std::string::npos && !finished) {
      // The block being written: its pressure solve needs every rank, so all of them have
      // finished writing the previous iteration's fields.
      if (has_p) complete_ = std::max(complete_, iteration - 1);
      return;
    }
    std::map<std::string, double> r;
    for (auto it = std::sregex_iterator(block.begin(), block.end(), solving);
         it != std::sregex_iterator(); ++it) {
      std::string field = (*it)[1].str();
      if (r.count(field)) continue;  // the first solve of the iteration
      std::string v = (*it)[2].str();
      r[field] = v == "nan" ? std::numeric_limits<double>::quiet_NaN() : std::stod(v);
    }
    residuals_[iteration] = r;
    if (has_p) complete_ = std::max(complete_, iteration - 1);
    if (next == std::string::npos) {
      complete_ = std::max(complete_, iteration);  // the solver has ended: all is written
      parsed_ = text.size();
      return;
    }
    parsed_ = next;
  }
}

std::map<std::string, double> ResidualLog::at(int iteration) const {
  auto it = residuals_.find(iteration);
  return it == residuals_.end() ? std::map<std::string, double>() : it->second;
}

std::string openfoam_malloc_tunables(const char* existing) {
  // Static thresholds (which also switch off glibc's adaptive ones): blocks under 256 MB come from
  // the heap, whose top is returned to the kernel only past 1 GB free, and grows by 64 MB more
  // than asked. Memory in use stays what the solver needs (its peak: 254 MB against 250 MB).
  std::string tunables =
      "glibc.malloc.mmap_threshold=268435456:glibc.malloc.trim_threshold=1073741824:"
      "glibc.malloc.top_pad=67108864";
  if (existing && *existing) tunables += std::string(":") + existing;
  return tunables;
}

namespace {

const std::map<std::string, std::string>& foam_env() {
  static const std::map<std::string, std::string> env = {
      {"WM_PROJECT_DIR", "/usr/share/openfoam"},
      {"OMPI_ALLOW_RUN_AS_ROOT", "1"},
      {"OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1"},
      {"OMPI_MCA_rmaps_base_oversubscribe", "1"},
      {"GLIBC_TUNABLES", openfoam_malloc_tunables(std::getenv("GLIBC_TUNABLES"))}};
  return env;
}

std::string tail(const std::string& text, size_t lines) {
  size_t at = text.size();
  for (size_t n = 0; n <= lines && at > 0; ++n) at = text.rfind('\n', at - 1);
  return at == std::string::npos ? text : text.substr(at + 1);
}

std::vector<std::string> time_folders(const fs::path& case_dir) {
  std::vector<std::pair<double, std::string>> times;
  for (const auto& entry : fs::directory_iterator(case_dir)) {
    if (!entry.is_directory()) continue;
    std::string n = entry.path().filename().string();
    char* end = nullptr;
    double t = std::strtod(n.c_str(), &end);
    if (end == n.c_str() || *end != '\0' || t <= 0) continue;
    times.push_back({t, n});
  }
  std::sort(times.begin(), times.end());
  std::vector<std::string> out;
  for (auto& t : times) out.push_back(t.second);
  return out;
}

std::string latest_time(const fs::path& case_dir) {
  std::vector<std::string> times = time_folders(case_dir);
  if (times.empty())
    throw Error(case_dir.string() + ": no solution time folder (the solve wrote nothing)");
  return times.back();
}

double patch_flow(const std::string& text, const std::string& patch) {
  std::regex re("sum\\(" + patch + "\\) of phi = ([-+0-9.eE]+)");
  double value = 0;
  bool found = false;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    value = std::stod((*it)[1].str());
    found = true;
  }
  if (!found) throw Error("postProcess printed no flow rate for patch " + patch);
  return value;
}

SolverRun parse_residuals(const std::string& text) {
  SolverRun r;
  std::regex time_re("\nTime = ([0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), time_re);
       it != std::sregex_iterator(); ++it)
    ++r.iterations;
  std::regex res_re("Initial residual = ([-+0-9.eE]+|nan)");
  // The largest initial residual of the last iteration.
  size_t last = text.rfind("\nTime = ");
  std::string tail_text = last == std::string::npos ? text : text.substr(last);
  for (auto it = std::sregex_iterator(tail_text.begin(), tail_text.end(), res_re);
       it != std::sregex_iterator(); ++it) {
    r.final_residual = std::max(r.final_residual, std::stod((*it)[1].str()));
  }
  return r;
}

CellVelocity read_velocity(const fs::path& file, size_t cells) {
  auto velocity = read_foam_vectors(file, cells);
  if (velocity.size() != cells) {
    throw Error(file.string() + ": " + std::to_string(velocity.size()) + " values for " +
                std::to_string(cells) + " cells");
  }
  return velocity;
}

// The solve's settings on a case description (the mesh and boundary part stays as it is).
void set_solver(FoamCaseSpec& spec, const fs::path& work, const SolverSettings& s) {
  spec.case_dir = work;
  spec.solver = s.application;
  spec.convection = s.convection;
  spec.iterations = s.iterations;
  spec.residual = s.residual;
  spec.end_time = s.end_time;
  spec.write_interval = s.write_interval;
  spec.delta_t = s.delta_t;
  spec.max_courant = s.adjust_time_step ? s.max_courant : 1e9;
  spec.processors = s.processors;
  spec.monitor_every = s.steady ? s.monitor_every : 0;
  spec.relax_u = s.relax_u;
  spec.relax_turbulence = s.relax_turbulence;
  spec.p_rel_tol = s.p_rel_tol;
  spec.potential_init = s.potential_init;
}

class OpenFoamBackend final : public SolverBackend {
 public:
  OpenFoamBackend(fs::path work, fs::path logs, fs::path environment, SolverSettings settings,
                  std::function<void(const std::string&)> note)
      : work_(std::move(work)),
        logs_(std::move(logs)),
        environment_(std::move(environment)),
        s_(std::move(settings)),
        note_(std::move(note)) {}

  Json describe() const override {
    return {{"name", "OpenFOAM"}, {"version", "v1912"}, {"application", s_.application}};
  }
  const Json& steps() const override { return steps_; }

  void prepare(const fs::path& case_dir, const Json& alternative) override {
    fs::remove_all(work_);
    if (alternative.is_null()) {
      FoamCaseSpec spec;
      set_solver(spec, work_, s_);
      fs::copy(case_dir, work_, fs::copy_options::recursive);
      write_solver_dictionaries(spec);
    } else {
      FoamCaseSpec spec = FoamCaseSpec::from_json(alternative, environment_);
      set_solver(spec, work_, s_);
      write_openfoam_case(spec);
    }
    if (!s_.adjust_time_step) {
      std::string control = read_file_bytes(work_ / "system" / "controlDict");
      control =
          std::regex_replace(control, std::regex("adjustTimeStep  yes;"), "adjustTimeStep  no;");
      write_file_atomic(work_ / "system" / "controlDict", control);
    }
  }

  size_t mesh() override {
    run("blockMesh", {"blockMesh"}, "mesh_failed");
    run("surfaceFeatureExtract", {"surfaceFeatureExtract"}, "mesh_failed");
    run("snappyHexMesh", {"snappyHexMesh", "-overwrite"}, "mesh_failed");
    std::string check = run("checkMesh", {"checkMesh"}, "mesh_failed");
    if (check.find("Mesh OK.") == std::string::npos) {
      throw SolverFailure{"mesh_failed", "checkMesh did not report the mesh OK (log: " +
                                             (logs_ / "checkMesh.log").string() + ")"};
    }
    meshed_ = true;
    std::smatch cells;
    std::regex_search(check, cells, std::regex("cells:\\s+([0-9]+)"));
    return cells.size() > 1 ? size_t(std::stoll(cells[1].str())) : 0;
  }

  MeshCells cells() override {
    // A fresh mesh: at 0/, then moved out so that the solver and decomposePar do not carry
    // them; a finished case: at its last time.
    std::string time = meshed_ ? "0" : latest_time(work_);
    run("cellGeometry",
        {"postProcess", "-funcs", "(writeCellCentres writeCellVolumes)", "-time", time}, "failed");
    MeshCells geo;
    geo.centres = read_foam_vectors(work_ / time / "C");
    geo.volumes = read_foam_scalars(work_ / time / "V", geo.centres.size());
    if (meshed_)
      for (const char* f : {"C", "Cx", "Cy", "Cz", "V"}) fs::remove(work_ / "0" / f);
    cells_ = geo.centres.size();
    return geo;
  }

  SolverRun solve(const Watch& watch) override {
    int np = std::max(1, s_.processors);
    if (s_.potential_init) run("potentialFoam", {"potentialFoam"}, "failed");
    addressing_.clear();
    if (np > 1) {
      run("decomposePar", {"decomposePar", "-force"}, "failed");
      for (int p = 0; p < np; ++p) {
        addressing_.push_back(read_foam_labels(work_ / ("processor" + std::to_string(p)) /
                                               "constant" / "polyMesh" / "cellProcAddressing"));
      }
    }
    std::vector<std::string> args = {s_.application};
    if (np > 1) args = {"mpirun", "-np", std::to_string(np), s_.application, "-parallel"};
    log_text_.clear();
    residuals_ = ResidualLog();
    last_read_ = 0;
    stop_requested_ = false;
    std::function<void()> poll;
    if (s_.steady && watch) poll = [&] { scan(watch, false); };
    std::string log = run(s_.application, args, "failed", poll);
    SolverRun r = parse_residuals(log);
    if (r.final_residual > 1e2) {
      throw SolverFailure{"diverged", s_.application + " diverged: residuals grew to " +
                                          format_significant(r.final_residual, 3)};
    }
    if (s_.steady && watch) scan(watch, true);
    if (np > 1) {
      run("reconstructPar", {"reconstructPar", s_.steady ? "-latestTime" : "-newTimes"}, "failed");
    }
    return r;
  }

  std::vector<VelocityFrame> frames(bool all_times) override {
    std::vector<std::string> times =
        all_times ? time_folders(work_) : std::vector<std::string>{latest_time(work_)};
    if (times.empty()) throw Error(work_.string() + ": no solution time folder to export");
    std::vector<VelocityFrame> out;
    for (const std::string& t : times)
      out.push_back({all_times ? std::stod(t) : 0.0, read_velocity(work_ / t / "U", cells_)});
    return out;
  }

  FlowRates flow_rates(const std::string& inlet, const std::string& outlet) override {
    std::string flows =
        run("flowRates",
            {"postProcess", "-funcs",
             "(flowRatePatch(name=" + inlet + ") flowRatePatch(name=" + outlet + "))", "-time",
             latest_time(work_)},
            "failed");
    return {patch_flow(flows, inlet), patch_flow(flows, outlet)};
  }

 private:
  // Runs one OpenFOAM step; throws SolverFailure on failure.
  std::string run(const std::string& name, std::vector<std::string> args,
                  const std::string& kind_on_fail, const std::function<void()>& poll = {}) {
    fs::path log_path = logs_ / (name + ".log");
    fs::remove(log_path);
    ProcessResult r = run_process(args, work_, log_path, s_.step_budget_s, foam_env(), poll);
    std::string text = read_file_bytes(log_path);
    steps_.push_back(
        {{"step", name}, {"seconds", r.seconds}, {"exit_code", r.exit_code}, {"signal", r.signal}});
    if (note_) note_(name + ": " + format_significant(r.seconds, 3) + " s");
    if (r.timed_out) {
      throw SolverFailure{"timed_out", name + " ran past its budget of " +
                                           format_number(s_.step_budget_s) +
                                           " s and was killed (log: " + log_path.string() + ")"};
    }
    // The banner says "Floating point exception trapping enabled"; a trapped one prints the
    // handler in its stack trace.
    bool fpe = r.signal == SIGFPE || text.find("sigFpe::sigHandler") != std::string::npos;
    bool nan =
        std::regex_search(text, std::regex("residual = -?nan|= nan|\\bnan\\b", std::regex::icase));
    if (fpe || nan) {
      throw SolverFailure{"diverged",
                          name + " diverged (" +
                              (fpe ? "floating point exception" : "NaN in the solution") +
                              "; log: " + log_path.string() + ")"};
    }
    if (r.exit_code != 0) {
      throw SolverFailure{kind_on_fail,
                          name + " failed with exit status " + std::to_string(r.exit_code) +
                              (r.signal ? " (signal " + std::to_string(r.signal) + ")" : "") +
                              "; last lines of " + log_path.string() + ":\n" + tail(text, 8)};
    }
    return text;
  }

  CellVelocity velocity_at(const std::string& time) const {
    if (addressing_.empty()) return read_velocity(work_ / time / "U", cells_);
    CellVelocity global(cells_);
    for (size_t p = 0; p < addressing_.size(); ++p) {
      const auto& map = addressing_[p];
      auto local =
          read_velocity(work_ / ("processor" + std::to_string(p)) / time / "U", map.size());
      for (size_t c = 0; c < map.size(); ++c) {
        if (size_t(map[c]) >= cells_)
          throw Error("cellProcAddressing of processor" + std::to_string(p) + " names cell " +
                      std::to_string(map[c]) + " of " + std::to_string(cells_));
        global[size_t(map[c])] = local[c];
      }
    }
    return global;
  }

  // Reads each U the running solver has written (decomposed or not) and hands it to the
  // watcher; asks the solver to stop once the watcher says so.
  void scan(const Watch& watch, bool finished) {
    std::ifstream in(logs_ / (s_.application + ".log"), std::ios::binary);
    if (in) {
      in.seekg(std::streamoff(log_text_.size()));
      log_text_.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    residuals_.update(log_text_, finished);
    fs::path times_dir = addressing_.empty() ? work_ : work_ / "processor0";
    if (!fs::exists(times_dir)) return;
    std::vector<int> ready;
    for (const std::string& t : time_folders(times_dir)) {
      char* end = nullptr;
      long v = std::strtol(t.c_str(), &end, 10);
      if (*end != '\0' || v <= last_read_ || v > residuals_.last_complete()) continue;
      ready.push_back(int(v));
    }
    std::sort(ready.begin(), ready.end());
    for (int t : ready) {
      CellVelocity velocity;
      try {
        velocity = velocity_at(std::to_string(t));
      } catch (const Error&) {
        if (!finished) continue;  // purged before it was read, or half there: the next one
        throw;
      }
      last_read_ = t;
      bool stop = watch(t, velocity, residuals_.at(t));
      if (stop && !stop_requested_ && !finished) {
        write_file_atomic(work_ / "autogdm.stop", "stop requested by autogdm solve\n");
        stop_requested_ = true;
      }
    }
  }

  fs::path work_, logs_, environment_;
  SolverSettings s_;
  std::function<void(const std::string&)> note_;
  Json steps_ = Json::array();
  bool meshed_ = false;
  size_t cells_ = 0;
  std::vector<std::vector<long long>> addressing_;  // per processor: local cell -> global cell
  ResidualLog residuals_;
  std::string log_text_;
  int last_read_ = 0;
  bool stop_requested_ = false;
};

}  // namespace

std::unique_ptr<SolverBackend> make_openfoam_backend(const fs::path& work, const fs::path& logs,
                                                     const fs::path& environment,
                                                     const SolverSettings& settings,
                                                     std::function<void(const std::string&)> note) {
  return std::make_unique<OpenFoamBackend>(work, logs, environment, settings, std::move(note));
}

}  // namespace autogdm
