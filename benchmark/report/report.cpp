#include "report/report.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "autogdm/benchmark/plume.hpp"
#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/png_file.hpp"
#include "autogdm/pipeline/random.hpp"
#include "autogdm/pipeline/version.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

std::string num(double v) {
  return format_significant(v, 6);
}

std::string fixed(double v, int decimals) {
  std::ostringstream s;
  s.imbue(std::locale::classic());
  s.setf(std::ios::fixed);
  s.precision(decimals);
  s << v;
  return s.str();
}

std::string fixed_interval(const Estimate& e, int decimals, double scale = 1) {
  return fixed(e.mean * scale, decimals) + " [" + fixed(e.low * scale, decimals) + ", " +
         fixed(e.high * scale, decimals) + "]";
}

const cv::Scalar kAgentColours[] = {{40, 40, 230},  {230, 120, 30}, {40, 180, 40},
                                    {200, 40, 200}, {30, 200, 220}, {120, 80, 40}};

}  // namespace

namespace {

// ".NAME" + suffix: the hidden siblings of a report folder (lock, staging, previous report).
std::string hidden(const std::string& name, const char* suffix) {
  std::string out(1, '.');
  out.append(name).append(suffix);
  return out;
}

void fsync_dir(const fs::path& dir) {
  int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    fsync(fd);
    close(fd);
  }
}

}  // namespace

ReportFolder::ReportFolder(const fs::path& out) {
  out_ = fs::absolute(out).lexically_normal();
  if (out_.filename().empty()) out_ = out_.parent_path();
  const fs::path parent = out_.parent_path();
  const std::string name = out_.filename().string();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw Error(parent.string() + ": cannot make the folder: " + ec.message());
  if (fs::exists(out_) && !fs::is_directory(out_))
    throw Error(out_.string() + ": exists and is not a folder; choose another --out");
  if (fs::is_directory(out_) && !fs::is_empty(out_) && !fs::exists(out_ / "summary.json"))
    throw Error(out_.string() +
                ": exists and is not a bench report (no summary.json); choose another --out (a "
                "report replaces the folder as a whole)");
  // The lock: a file beside OUT, locked and then checked to be the file still at that path (a
  // bench that finished may have removed it in between).
  const fs::path lock = parent / hidden(name, ".lock");
  for (int tries = 0; tries < 100 && lock_fd_ < 0; ++tries) {
    int fd = open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw Error(lock.string() + ": cannot make the lock file: " + std::strerror(errno));
    if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
      close(fd);
      throw Error(out_.string() +
                  ": another autogdm bench is writing this report; wait for it to end or choose "
                  "another --out");
    }
    struct stat a {};
    struct stat b {};
    if (fstat(fd, &a) == 0 && stat(lock.c_str(), &b) == 0 && a.st_ino == b.st_ino &&
        a.st_dev == b.st_dev)
      lock_fd_ = fd;
    else
      close(fd);
  }
  if (lock_fd_ < 0) throw Error(lock.string() + ": cannot hold the lock");
  // What a bench killed before its commit left (it held this lock, so it is gone).
  for (const auto& entry : fs::directory_iterator(parent, ec)) {
    std::string n = entry.path().filename().string();
    if (n.rfind(hidden(name, ".partial-"), 0) == 0 || n.rfind(hidden(name, ".old-"), 0) == 0)
      fs::remove_all(entry.path(), ec);
  }
  std::string pattern = (parent / hidden(name, ".partial-XXXXXX")).string();
  if (!mkdtemp(pattern.data()))
    throw Error(parent.string() + ": cannot make a staging folder: " + std::strerror(errno));
  staging_ = pattern;
  chmod(staging_.c_str(), 0755);
}

ReportFolder::~ReportFolder() {
  std::error_code ec;
  if (!committed_ && !staging_.empty()) fs::remove_all(staging_, ec);
  if (lock_fd_ >= 0) {
    fs::remove(out_.parent_path() / hidden(out_.filename().string(), ".lock"), ec);
    close(lock_fd_);
  }
}

std::string ReportFolder::final_text(const std::string& text) const {
  std::string out = text, from = staging_.string(), to = out_.string();
  for (size_t at = out.find(from); at != std::string::npos; at = out.find(from, at + to.size()))
    out.replace(at, from.size(), to);
  return out;
}

void ReportFolder::commit() {
  fsync_dir(staging_);
  const fs::path parent = out_.parent_path();
  if (fs::exists(out_)) {
    // One atomic swap where the file system has it; else two renames (between them OUT is
    // missing, the previous report under .NAME.old-*, which the next bench removes).
    if (renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, out_.c_str(), RENAME_EXCHANGE) != 0) {
      std::string tag = staging_.filename().string();
      fs::path old =
          parent / hidden(out_.filename().string(), ".old-").append(tag.substr(tag.size() - 6));
      fs::rename(out_, old);
      fs::rename(staging_, out_);
      staging_ = old;
    }
    committed_ = true;
    fsync_dir(parent);
    std::error_code ec;
    fs::remove_all(staging_, ec);  // (now the previous report)
    return;
  }
  fs::rename(staging_, out_);
  committed_ = true;
  fsync_dir(parent);
}

const std::vector<Metric>& run_metrics() {
  static const std::vector<Metric> metrics = {
      {"success_rate", "success", "%", true,
       [](const RunResult& r) { return r.success ? 100.0 : 0.0; }},
      {"avg_distance", "avg distance", "m", false,
       [](const RunResult& r) { return r.avg_distance; }},
      {"time_to_source", "avg time to source", "s", false,
       [](const RunResult& r) { return r.agents_time_to_source; }},
      {"first_arrival", "first arrival", "s", false,
       [](const RunResult& r) { return r.time_to_source; }},
      {"collisions", "collisions per run", "", false,
       [](const RunResult& r) { return double(r.collisions); }},
      {"path_efficiency", "path efficiency", "", true,
       [](const RunResult& r) { return r.path_efficiency; }},
  };
  return metrics;
}

Summary summarize(const BenchResults& results, int resamples, uint64_t seed) {
  Summary s;
  const auto& metrics = run_metrics();
  for (size_t c = 0; c < results.controllers.size(); ++c) {
    ControllerSummary cs;
    cs.label = results.controllers[c].label;
    if (c < results.trusted.size()) cs.trusted = results.trusted[c];
    double wall = 0;
    std::vector<std::vector<double>> values(metrics.size());
    for (const RunResult& r : results.runs[c]) {
      ++cs.runs;
      if (!r.ok)
        cs.failures.push_back({r.environment + " r" + std::to_string(r.repeat), r.failure});
      // Every run counts: a failed one as the miss score_failed_run made it (only runs of an
      // environment that could not be loaded are left out, for every controller alike).
      if (!r.counted) continue;
      ++cs.counted;
      if (r.ok) {
        ++cs.completed;
        wall += r.wall_seconds;
      }
      for (size_t m = 0; m < metrics.size(); ++m) values[m].push_back(metrics[m].of(r));
    }
    cs.mean_wall_seconds = cs.completed ? wall / cs.completed : 0;
    for (size_t m = 0; m < metrics.size(); ++m)
      cs.metrics.push_back(bootstrap_mean(values[m], resamples, mix_seed(seed, c * 16 + m)));
    s.controllers.push_back(std::move(cs));
  }
  for (size_t a = 0; a < results.controllers.size(); ++a) {
    for (size_t b = a + 1; b < results.controllers.size(); ++b) {
      for (size_t m = 0; m < 3; ++m) {  // the paper's three metrics
        std::vector<double> va, vb;
        for (size_t k = 0; k < results.runs[a].size(); ++k) {
          const RunResult &ra = results.runs[a][k], &rb = results.runs[b][k];
          if (!ra.counted || !rb.counted) continue;  // every pair, failed runs included
          va.push_back(metrics[m].of(ra));
          vb.push_back(metrics[m].of(rb));
        }
        Comparison cmp;
        cmp.a = results.controllers[a].label;
        cmp.b = results.controllers[b].label;
        cmp.metric = metrics[m].key;
        cmp.pairs = int(va.size());
        for (size_t k = 0; k < va.size(); ++k)
          cmp.mean_difference += (va[k] - vb[k]) / double(va.size());
        cmp.p_value =
            paired_bootstrap_p(va, vb, resamples, mix_seed(seed, 1000 + a * 64 + b * 4 + m));
        s.comparisons.push_back(cmp);
      }
    }
  }
  return s;
}

std::string score_table(const Summary& summary) {
  std::ostringstream t;
  t << "| controller | success [%] | avg distance [m] | avg time to source [s] | first arrival "
       "[s] | collisions per run | path efficiency | runs | failed |\n"
       "|---|---|---|---|---|---|---|---|---|\n";
  for (const ControllerSummary& c : summary.controllers) {
    const int failed = c.runs - c.completed;
    t << "| " << c.label;
    if (c.counted == 0) {
      t << " | - | - | - | - | - | - | " << c.runs << " | " << failed << " |\n";
      continue;
    }
    t << " | " << fixed_interval(c.metrics[0], 0) << " | " << fixed_interval(c.metrics[1], 2)
      << " | " << fixed_interval(c.metrics[2], 1) << " | " << fixed_interval(c.metrics[3], 1)
      << " | " << fixed_interval(c.metrics[4], 2) << " | " << fixed_interval(c.metrics[5], 2)
      << " | " << c.counted << " | " << failed << " |\n";
  }
  return t.str();
}

void write_report(const fs::path& out, const BenchResults& results, const Summary& summary,
                  const Json& options) {
  fs::create_directories(out);
  // runs.csv: one row per run and agent (one row for a failed run).
  std::ostringstream csv;
  csv << "controller,environment,repeat,agent,status,failure,run_success,run_time_to_source_s,"
         "run_avg_distance_m,run_collisions,run_path_efficiency,agent_reached,"
         "agent_time_to_source_s,agent_avg_distance_m,agent_crashed,agent_crash_time_s,"
         "agent_crash_reason,agent_path_length_m,agent_shortest_path_m,agent_path_efficiency,"
         "spawn_x_m,spawn_y_m,heading_deg,agent_min_distance_m\n";
  for (size_t c = 0; c < results.controllers.size(); ++c) {
    const std::string label = csv_field(results.controllers[c].label);
    for (const RunResult& r : results.runs[c]) {
      std::string run = label + "," + csv_field(r.environment) + "," + std::to_string(r.repeat);
      if (!r.ok) {
        csv << run << ",,failed," << csv_field(r.failure) << ",,,,,,,,,,,,,,,,,,\n";
        continue;
      }
      std::string totals = std::string(r.success ? "1" : "0") + "," + num(r.time_to_source) + "," +
                           num(r.avg_distance) + "," + std::to_string(r.collisions) + "," +
                           num(r.path_efficiency);
      for (size_t a = 0; a < r.agents.size(); ++a) {
        const AgentResult& g = r.agents[a];
        csv << run << "," << a << ",ok,," << totals << "," << (g.reached ? 1 : 0) << ","
            << num(g.time_to_source) << "," << num(g.avg_distance) << "," << (g.crashed ? 1 : 0)
            << "," << (g.crashed ? num(g.crash_time) : "") << "," << g.crash_reason << ","
            << num(g.path_length) << "," << num(g.shortest_path) << "," << num(g.path_efficiency)
            << "," << num(g.spawn.position.x) << "," << num(g.spawn.position.y) << ","
            << num(g.spawn.heading * 180 / M_PI) << "," << num(g.min_distance) << "\n";
      }
    }
  }
  write_file_atomic(out / "runs.csv", csv.str());
  // tracks.csv: every recorded track point (bench --tracks all records every run's).
  std::ostringstream tracks;
  tracks << "controller,environment,repeat,agent,t_s,x_m,y_m\n";
  bool any_track = false;
  for (size_t c = 0; c < results.controllers.size(); ++c) {
    const std::string label = csv_field(results.controllers[c].label);
    for (const RunResult& r : results.runs[c]) {
      for (size_t a = 0; a < r.agents.size(); ++a) {
        const std::vector<Vec2>& track = r.agents[a].track;
        double every = track.size() > 1 ? r.track_dt : 0;
        for (size_t k = 0; k < track.size(); ++k) {
          any_track = true;
          double t = k + 1 == track.size() ? r.run_length : double(k) * every;
          tracks << label << "," << csv_field(r.environment) << "," << r.repeat << "," << a << ","
                 << num(t) << "," << num(track[k].x) << "," << num(track[k].y) << "\n";
        }
      }
    }
  }
  if (any_track) write_file_atomic(out / "tracks.csv", tracks.str());
  // runs.json: every run's results without tracks, for `autogdm bench merge`.
  {
    Json runs = Json::array();
    for (size_t c = 0; c < results.controllers.size(); ++c) {
      Json list = Json::array();
      for (const RunResult& r : results.runs[c]) {
        Json x = run_result_to_json(r);
        for (Json& a : x["agents"]) a.erase("track");
        list.push_back(std::move(x));
      }
      Json described = results.controllers[c].describe();
      if (c < results.trusted.size() && !results.trusted[c].empty())
        described["trusted"] = results.trusted[c];
      runs.push_back({{"controller", described}, {"runs", list}});
    }
    write_json_file(out / "runs.json", {{"format", "autogdm.bench-runs"},
                                        {"format_version", 1},
                                        {"repeats", results.repeats},
                                        {"success_radius", results.success_radius},
                                        {"controllers", runs}});
  }

  const auto& metrics = run_metrics();
  Json j;
  j["tool"] = {{"name", "autogdm bench"}, {"version", kAutogdmVersion}};
  j["options"] = options;
  j["repeats"] = results.repeats;
  j["wall_seconds"] = results.wall_seconds;
  j["dataset_verified"] = results.dataset_verified;
  Json envs = Json::array();
  for (const EnvironmentInfo& e : results.environments) {
    Json x = {{"name", e.name}, {"path", fs::absolute(e.path).lexically_normal().string()}};
    if (e.failure.empty()) {
      x["gas_sha256"] = e.gas_sha256;
      x["source"] = {e.source.x, e.source.y};
      x["flight_height"] = e.flight_height;
    } else {
      x["failure"] = e.failure;
    }
    envs.push_back(x);
  }
  j["environments"] = envs;
  Json controllers = Json::array();
  for (size_t c = 0; c < summary.controllers.size(); ++c) {
    const ControllerSummary& s = summary.controllers[c];
    Json x = results.controllers[c].describe();
    if (c < results.trusted.size() && !results.trusted[c].empty())
      x["trusted"] = results.trusted[c];
    x["runs"] = s.runs;
    x["completed"] = s.completed;
    x["counted"] = s.counted;
    x["failed"] = s.runs - s.completed;
    x["mean_wall_seconds_per_run"] = s.mean_wall_seconds;
    Json ms = Json::object();
    for (size_t m = 0; m < metrics.size(); ++m) {
      const Estimate& e = s.metrics[m];
      ms[metrics[m].key] = {
          {"mean", e.mean}, {"ci95", {e.low, e.high}}, {"n", e.n}, {"unit", metrics[m].unit}};
    }
    x["metrics"] = ms;
    Json failures = Json::array();
    for (const auto& [run, why] : s.failures) failures.push_back({{"run", run}, {"reason", why}});
    x["failures"] = failures;
    controllers.push_back(x);
  }
  j["controllers"] = controllers;
  Json comparisons = Json::array();
  for (const Comparison& c : summary.comparisons) {
    comparisons.push_back({{"a", c.a},
                           {"b", c.b},
                           {"metric", c.metric},
                           {"mean_difference", c.mean_difference},
                           {"p_value", c.p_value},
                           {"pairs", c.pairs}});
  }
  j["comparisons"] = comparisons;
  write_json_file(out / "summary.json", j);

  std::ostringstream md;
  double never = options.value("never_time", 0.0);
  std::string never_text = never > 0 ? format_number(never) + " s" : std::string("the run length");
  std::string sensor = options.value("gas_sensor", std::string("ideal"));
  std::string sensor_text = "gas sensor " + sensor;
  if (sensor == "mox") {
    sensor_text += " (rise " + format_number(options.value("mox_rise_s", 0.0)) + " s, decay " +
                   format_number(options.value("mox_decay_s", 0.0)) + " s, noise " +
                   format_number(options.value("mox_noise", 0.0)) + ")";
  } else if (sensor == "pid") {
    sensor_text += " (tau " + format_number(options.value("pid_tau_s", 0.0)) + " s, noise " +
                   format_number(options.value("pid_noise", 0.0)) + " ppm)";
  }
  if (options.value("sensor_rate", 0.0) > 0)
    sensor_text += " at " + format_number(options.value("sensor_rate", 0.0)) + " Hz";
  md << "# autogdm bench\n\n";
  if (options.value("suite", Json()).is_object()) {
    const Json& s = options["suite"];
    md << "Suite: " << s.value("name", std::string()) << " version " << s.value("version", 0)
       << " (" << s.value("file", std::string()) << ", SHA-256 "
       << s.value("sha256", std::string()).substr(0, 12) << "). ";
  }
  md << "World rules: " << options.value("rules", std::string("autogdm-1")) << "; " << sensor_text
     << ". " << results.environments.size() << " environments x " << results.repeats
     << " repeats per controller; " << options.value("agents", 3) << " agents, "
     << format_number(options.value("run_length", 100.0)) << " s runs at "
     << format_number(options.value("speed", 0.5)) << " m/s, success within "
     << format_number(options.value("success_radius", 1.5))
     << " m. Means with 95 % bootstrap intervals (" << options.value("bootstrap", 0)
     << " resamples). Time to source is the mean over agents of their first arrival (" << never_text
     << " for an agent that never got there); first arrival is the first agent's (the run "
        "length when none did); path efficiency is the shortest feasible path over the path "
        "flown by the first agent to arrive (0 when none did). Every run counts: a failed run "
        "(a plug-in's crash, hang or bad answer) is a miss, its agents' times the never time, its "
        "distance that of the agents held where they were when it failed.\n\n"
     << score_table(summary);
  if (!summary.comparisons.empty()) {
    md << "\n## Paired comparisons\n\nTwo-sided paired bootstrap p-values over every pair of "
          "runs (same environments and starts; failed runs as scored); difference = first - "
          "second.\n\n"
          "| first | second | success diff [%] (p) | distance diff [m] (p) | time diff [s] (p) |\n"
          "|---|---|---|---|---|\n";
    for (size_t k = 0; k + 2 < summary.comparisons.size(); k += 3) {
      const Comparison *s = &summary.comparisons[k], *d = &summary.comparisons[k + 1],
                       *t = &summary.comparisons[k + 2];
      md << "| " << s->a << " | " << s->b << " | " << fixed(s->mean_difference, 1) << " ("
         << format_significant(s->p_value, 2) << ") | " << fixed(d->mean_difference, 2) << " ("
         << format_significant(d->p_value, 2) << ") | " << fixed(t->mean_difference, 1) << " ("
         << format_significant(t->p_value, 2) << ") |\n";
    }
  }
  bool any_failure = false;
  for (const ControllerSummary& c : summary.controllers)
    any_failure = any_failure || !c.failures.empty();
  if (any_failure) {
    md << "\n## Failed runs\n\n| controller | run | reason |\n|---|---|---|\n";
    for (const ControllerSummary& c : summary.controllers) {
      for (const auto& [run, why] : c.failures) {
        std::string reason = why;
        std::replace(reason.begin(), reason.end(), '|', '/');
        std::replace(reason.begin(), reason.end(), '\n', ' ');
        md << "| " << c.label << " | " << run << " | " << reason << " |\n";
      }
    }
  }
  write_file_atomic(out / "summary.md", md.str());

  // metrics.png: one panel per metric, a point and its interval per controller.
  int panel_w = 300, panel_h = 60 + 34 * int(summary.controllers.size()), label_w = 190;
  cv::Mat image(panel_h, label_w + panel_w * int(metrics.size()), CV_8UC3,
                cv::Scalar(255, 255, 255));
  for (size_t c = 0; c < summary.controllers.size(); ++c) {
    cv::putText(image, summary.controllers[c].label.substr(0, 26), {6, 64 + 34 * int(c)},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (size_t m = 0; m < metrics.size(); ++m) {
    int x0 = label_w + panel_w * int(m) + 20, x1 = x0 + panel_w - 40;
    double lo = 0, hi = metrics[m].key == "success_rate" ? 100 : 0;
    for (const ControllerSummary& c : summary.controllers)
      if (c.counted) hi = std::max(hi, c.metrics[m].high);
    if (metrics[m].key == "path_efficiency") hi = std::max(hi, 1.0);
    if (hi <= lo) hi = lo + 1;
    auto px = [&](double v) { return int(x0 + (v - lo) / (hi - lo) * (x1 - x0)); };
    std::string title =
        metrics[m].title + (metrics[m].unit.empty() ? "" : " [" + metrics[m].unit + "]");
    cv::putText(image, title, {x0, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    cv::line(image, {x0, panel_h - 18}, {x1, panel_h - 18}, cv::Scalar(0, 0, 0), 1);
    for (double v : {lo, (lo + hi) / 2, hi}) {
      cv::line(image, {px(v), panel_h - 22}, {px(v), panel_h - 14}, cv::Scalar(0, 0, 0), 1);
      cv::putText(image, format_significant(v, 3), {px(v) - 12, panel_h - 2},
                  cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    }
    for (size_t c = 0; c < summary.controllers.size(); ++c) {
      const ControllerSummary& s = summary.controllers[c];
      if (!s.counted) continue;
      int y = 60 + 34 * int(c);
      const Estimate& e = s.metrics[m];
      cv::line(image, {px(e.low), y}, {px(e.high), y}, cv::Scalar(90, 90, 90), 2, cv::LINE_AA);
      cv::line(image, {px(e.low), y - 5}, {px(e.low), y + 5}, cv::Scalar(90, 90, 90), 1);
      cv::line(image, {px(e.high), y - 5}, {px(e.high), y + 5}, cv::Scalar(90, 90, 90), 1);
      cv::circle(image, {px(e.mean), y}, 4, cv::Scalar(200, 60, 20), cv::FILLED, cv::LINE_AA);
    }
  }
  write_png(out / "metrics.png", image);
}

void write_trajectory_plots(const fs::path& out, const World& w, size_t e,
                            const BenchResults& results) {
  int scale = std::max(1, 600 / std::max(w.nx, w.ny));
  // Free space white, the mean plume (log scale) from white to red, walls dark grey.
  cv::Mat colour = plume_picture(w.nx, w.ny, w.solid, w.gas.time_average(), 80);
  cv::Mat base;
  cv::resize(colour, base, cv::Size(w.nx * scale, w.ny * scale), 0, 0, cv::INTER_NEAREST);
  auto pixel = [&](Vec2 p) {
    return cv::Point(int(std::lround((p.x - w.origin.x) / w.cell * scale)),
                     int(std::lround((w.ny - (p.y - w.origin.y) / w.cell) * scale)));
  };
  const size_t nr = size_t(results.repeats);
  for (size_t c = 0; c < results.controllers.size(); ++c) {
    const RunResult& r = results.runs[c][e * nr];
    if (!r.ok) continue;
    cv::Mat image = base.clone();
    double radius = results.success_radius;
    cv::circle(image, pixel(w.source), int(radius / w.cell * scale), cv::Scalar(0, 0, 0), 1,
               cv::LINE_AA);
    cv::circle(image, pixel(w.source), 5, cv::Scalar(0, 0, 0), cv::FILLED, cv::LINE_AA);
    for (size_t a = 0; a < r.agents.size(); ++a) {
      const AgentResult& g = r.agents[a];
      cv::Scalar col = kAgentColours[a % 6];
      for (size_t k = 1; k < g.track.size(); ++k)
        cv::line(image, pixel(g.track[k - 1]), pixel(g.track[k]), col, 2, cv::LINE_AA);
      cv::circle(image, pixel(g.spawn.position), 5, col, 2, cv::LINE_AA);
      if (g.crashed && !g.track.empty()) {
        cv::Point p = pixel(g.track.back());
        cv::line(image, p - cv::Point(6, 6), p + cv::Point(6, 6), cv::Scalar(0, 0, 255), 2);
        cv::line(image, p - cv::Point(-6, 6), p + cv::Point(-6, 6), cv::Scalar(0, 0, 255), 2);
      }
    }
    cv::Mat framed(image.rows + 30, image.cols, CV_8UC3, cv::Scalar(255, 255, 255));
    image.copyTo(framed(cv::Rect(0, 30, image.cols, image.rows)));
    std::string title =
        results.controllers[c].label + " on " + w.name + ", repeat 0: " +
        (r.success ? "found in " + format_significant(r.time_to_source, 4) + " s" : "not found");
    cv::putText(framed, title, {6, 21}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1,
                cv::LINE_AA);
    std::string label;
    for (char ch : results.controllers[c].label)
      label += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '-' || ch == '.') ? ch : '_';
    write_png(out / "trajectories" / label / (w.name + "-r0.png"), framed);
  }
}

BenchResults read_report_runs(const fs::path& report, Json* options) {
  for (const char* file : {"summary.json", "runs.json"}) {
    if (!fs::exists(report / file))
      throw Error((report / file).string() + ": missing; is " + report.string() +
                  " an autogdm bench report (written by this version)?");
  }
  Json summary = read_json_file(report / "summary.json");
  Json runs = read_json_file(report / "runs.json");
  if (runs.value("format", std::string()) != "autogdm.bench-runs")
    throw Error((report / "runs.json").string() + ": not an autogdm bench runs file");
  if (options) *options = summary.value("options", Json::object());
  BenchResults results;
  results.repeats = runs.at("repeats").get<int>();
  results.success_radius = runs.value("success_radius", 1.5);
  results.wall_seconds = summary.value("wall_seconds", 0.0);
  for (const Json& e : summary.at("environments")) {
    EnvironmentInfo info;
    info.name = e.at("name").get<std::string>();
    info.path = e.value("path", std::string());
    info.gas_sha256 = e.value("gas_sha256", std::string());
    info.failure = e.value("failure", std::string());
    if (e.contains("source"))
      info.source = {e["source"][0].get<double>(), e["source"][1].get<double>()};
    info.flight_height = e.value("flight_height", 0.0);
    results.environments.push_back(info);
  }
  for (const Json& c : runs.at("controllers")) {
    results.controllers.push_back(ControllerSpec::from_record(c.at("controller")));
    results.trusted.push_back(c.at("controller").value("trusted", std::string()));
    std::vector<RunResult> list;
    for (const Json& r : c.at("runs")) {
      Json full = r;
      for (Json& a : full["agents"]) a["track"] = Json::array();
      list.push_back(run_result_from_json(full));
    }
    results.runs.push_back(std::move(list));
  }
  return results;
}

void write_leaderboard(const fs::path& out, const Summary& summary, const Json& options,
                       const Summary* dev) {
  std::vector<size_t> order(summary.controllers.size());
  for (size_t c = 0; c < order.size(); ++c) order[c] = c;
  auto mean = [&](size_t c, size_t m) {
    return summary.controllers[c].counted ? summary.controllers[c].metrics[m].mean : -1e300;
  };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (mean(a, 0) != mean(b, 0)) return mean(a, 0) > mean(b, 0);
    return mean(a, 1) < mean(b, 1);
  });
  auto p_value = [&](const std::string& a, const std::string& b) {
    for (const Comparison& c : summary.comparisons)
      if (c.metric == "success_rate" && ((c.a == a && c.b == b) || (c.a == b && c.b == a)))
        return c.p_value;
    return std::nan("");
  };
  std::ostringstream md;
  md << "# Leaderboard\n\n";
  const Json suite = options.value("suite", Json());
  const bool test = suite.is_object() && suite.value("split", std::string()) == "test";
  if (suite.is_object()) {
    md << "Suite " << suite.value("name", std::string()) << " version " << suite.value("version", 0)
       << " (SHA-256 " << suite.value("sha256", std::string()).substr(0, 12) << "), ";
    if (test)
      md << "test split drawn from seed " << suite.value("test_seed", -1)
         << " (held out: no controller was tuned on it); ranked on it, with the dev split (the "
            "environments built-ins may have been tuned on) beside. ";
    else
      md << "dev split (the environments built-ins may have been tuned on; rank on a held-out "
            "test split with --test-seed N). ";
  }
  md << "Ranked by success, then average distance; 95 % bootstrap intervals; p: paired bootstrap "
        "p-value of the success difference with the next one down. Every run counts: a failed "
        "run is a miss.\n\n"
     << "| rank | controller | success [%] | avg distance [m] | avg time to source [s] | p vs "
        "next | runs | failed |"
     << (dev ? " dev success [%] |" : "") << "\n|---|---|---|---|---|---|---|---|"
     << (dev ? "---|" : "") << "\n";
  auto dev_success = [&](const std::string& label) {
    if (!dev) return std::string();
    for (const ControllerSummary& d : dev->controllers)
      if (d.label == label && d.counted) {
        std::string cell(1, ' ');
        cell.append(format_significant(d.metrics[0].mean, 3)).append(" [");
        cell.append(format_significant(d.metrics[0].low, 3)).append(", ");
        cell.append(format_significant(d.metrics[0].high, 3)).append("] |");
        return cell;
      }
    return std::string(" - |");
  };
  auto interval = [&](const Estimate& e) {
    return format_significant(e.mean, 3) + " [" + format_significant(e.low, 3) + ", " +
           format_significant(e.high, 3) + "]";
  };
  for (size_t k = 0; k < order.size(); ++k) {
    const ControllerSummary& c = summary.controllers[order[k]];
    md << "| " << k + 1 << " | " << c.label
       << (c.trusted.empty() ? "" : " (trusted: " + c.trusted + ")") << " | ";
    if (!c.counted) {
      md << "- | - | - | - | " << c.runs << " | " << c.runs - c.completed << " |"
         << dev_success(c.label) << "\n";
      continue;
    }
    double p = k + 1 < order.size() ? p_value(c.label, summary.controllers[order[k + 1]].label)
                                    : std::nan("");
    md << interval(c.metrics[0]) << " | " << interval(c.metrics[1]) << " | "
       << interval(c.metrics[2]) << " | " << (std::isnan(p) ? "" : format_significant(p, 2))
       << " | " << c.counted << " | " << c.runs - c.completed << " |" << dev_success(c.label)
       << "\n";
  }
  write_file_atomic(out / "leaderboard.md", md.str());

  // leaderboard.png: success with its interval per controller, best on top.
  int row = 30, label_w = 220, plot_w = 420;
  cv::Mat image(50 + row * int(order.size()), label_w + plot_w + 40, CV_8UC3,
                cv::Scalar(255, 255, 255));
  auto px = [&](double v) { return int(label_w + v / 100.0 * plot_w); };
  cv::putText(image, "success [%], 95 % interval", {label_w, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  int axis = 30 + row * int(order.size());
  cv::line(image, {px(0), axis}, {px(100), axis}, cv::Scalar(0, 0, 0), 1);
  for (double v : {0.0, 25.0, 50.0, 75.0, 100.0}) {
    cv::line(image, {px(v), axis - 3}, {px(v), axis + 3}, cv::Scalar(0, 0, 0), 1);
    cv::putText(image, format_significant(v, 3), {px(v) - 8, axis + 16}, cv::FONT_HERSHEY_SIMPLEX,
                0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  for (size_t k = 0; k < order.size(); ++k) {
    const ControllerSummary& c = summary.controllers[order[k]];
    int y = 36 + row * int(k);
    cv::putText(image, std::to_string(k + 1) + ". " + c.label.substr(0, 24), {6, y + 4},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    if (!c.counted) continue;
    const Estimate& e = c.metrics[0];
    cv::rectangle(image, {px(0), y - 7}, {px(e.mean), y + 7}, cv::Scalar(220, 170, 120),
                  cv::FILLED);
    cv::line(image, {px(e.low), y}, {px(e.high), y}, cv::Scalar(40, 40, 40), 2, cv::LINE_AA);
    cv::line(image, {px(e.low), y - 5}, {px(e.low), y + 5}, cv::Scalar(40, 40, 40), 1);
    cv::line(image, {px(e.high), y - 5}, {px(e.high), y + 5}, cv::Scalar(40, 40, 40), 1);
  }
  write_png(out / "leaderboard.png", image);
}

namespace {

// Merges `reports` into `out` (the report, no leaderboard); returns the summary and the options.
std::pair<Summary, Json> merge_into(const std::vector<fs::path>& reports, const fs::path& out,
                                    int resamples, bool allow_trusted) {
  if (reports.size() < 2) throw Error("bench merge needs at least two report folders");
  BenchResults merged;
  Json first_options;
  std::string first;
  auto same = [](const Json& a, const Json& b, const char* key) {
    return a.value(key, Json()) == b.value(key, Json());
  };
  for (const fs::path& report : reports) {
    Json options;
    BenchResults r = read_report_runs(report, &options);
    if (!options.value("suite", Json()).is_object())
      throw Error(report.string() +
                  ": not run on a suite (autogdm bench --suite); only suite "
                  "reports merge into a leaderboard");
    if (first.empty()) {
      first = report.string();
      first_options = options;
      merged = r;
      merged.controllers.clear();
      merged.runs.clear();
      merged.trusted.clear();
    } else {
      const Json &a = first_options["suite"], &b = options["suite"];
      if (!same(a, b, "split") || !same(a, b, "test_seed"))
        throw Error(report.string() + " and " + first +
                    " scored different splits of the suite (dev, or test from another seed): "
                    "their environments differ");
      if (!same(a, b, "name") || !same(a, b, "version") || !same(a, b, "sha256"))
        throw Error(report.string() + " was run on suite " + b.value("name", std::string()) +
                    " version " + std::to_string(b.value("version", 0)) + ", " + first + " on " +
                    a.value("name", std::string()) + " version " +
                    std::to_string(a.value("version", 0)) +
                    " (or their suite files differ): their numbers do not compare");
      for (const char* key : {"seed", "repeats", "rules"}) {
        if (!same(first_options, options, key))
          throw Error(report.string() + " and " + first + " differ in --" + key +
                      ": their runs are not paired");
      }
      if (r.environments.size() != merged.environments.size())
        throw Error(report.string() + " and " + first + " scored different environments");
      for (size_t e = 0; e < r.environments.size(); ++e) {
        if (r.environments[e].name != merged.environments[e].name ||
            r.environments[e].gas_sha256 != merged.environments[e].gas_sha256)
          throw Error(report.string() + " and " + first + " scored different environments (" +
                      r.environments[e].name + ")");
      }
    }
    for (size_t c = 0; c < r.controllers.size(); ++c) {
      if (!allow_trusted && c < r.trusted.size() && !r.trusted[c].empty())
        throw Error(report.string() + ": controller " + r.controllers[c].label +
                    " was not confined (" + r.trusted[c] +
                    "); a leaderboard takes confined scores only (--allow-trusted to take it)");
      for (const ControllerSpec& have : merged.controllers) {
        if (have.label == r.controllers[c].label)
          throw Error("controller " + have.label + " is in more than one report (" +
                      report.string() + "); give one a new label (LABEL=SPEC) and run it again");
      }
      merged.controllers.push_back(r.controllers[c]);
      merged.runs.push_back(r.runs[c]);
      merged.trusted.push_back(c < r.trusted.size() ? r.trusted[c] : std::string());
    }
    merged.wall_seconds += r.wall_seconds;
  }
  uint64_t seed = uint64_t(first_options.value("seed", 1));
  Summary summary = summarize(merged, resamples, seed);
  Json options = first_options;
  Json sources = Json::array();
  for (const fs::path& report : reports) sources.push_back(fs::absolute(report).string());
  options["merged_from"] = sources;
  write_report(out, merged, summary, options);
  return {summary, options};
}

}  // namespace

void merge_reports(const std::vector<fs::path>& reports, const fs::path& out, int resamples,
                   bool allow_trusted) {
  auto [summary, options] = merge_into(reports, out, resamples, allow_trusted);
  // Test-split reports carry their dev split's report in dev/: merged alike, shown beside.
  if (options["suite"].value("split", std::string()) == "test") {
    std::vector<fs::path> devs;
    for (const fs::path& r : reports) {
      if (!fs::exists(r / "dev" / "runs.json"))
        throw Error(r.string() + ": a test-split report without its dev/ report");
      devs.push_back(r / "dev");
    }
    Summary dev = merge_into(devs, out / "dev", resamples, allow_trusted).first;
    write_leaderboard(out, summary, options, &dev);
    return;
  }
  write_leaderboard(out, summary, options);
}

}  // namespace autogdm
