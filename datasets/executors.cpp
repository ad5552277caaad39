#include "executors.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

bool is_done(const DatasetPlan& plan, int k) {
  fs::path s = plan.dir / ".build" / (environment_name(k, plan.count) + ".json");
  if (!fs::exists(s)) return false;
  try {
    return read_json_file(s).value("status", "") == "done";
  } catch (const Error&) {
    return false;
  }
}

// Output of a command line, or throws with it.
std::string capture(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) throw Error("cannot run " + command);
  std::string out;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  int status = pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  if (status != 0) throw Error(command + " failed: " + out);
  return out;
}

std::string self_path() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  fs::path front = self.parent_path() / "autogdm";
  return fs::exists(front) ? front.string() : "autogdm";
}

int report(const DatasetPlan& plan, bool quiet) {
  Json m = collect_dataset(plan.dir);
  int failed = m["failed"];
  if (!quiet) {
    std::cerr << "dataset: " << m["done"].get<int>() << "/" << plan.count << " done, " << failed
              << " failed; manifest " << (plan.dir / "manifest.json").string() << ", card "
              << (plan.dir / "README.md").string() << '\n';
    for (const Json& e : m["environments"])
      if (e["status"] == "failed")
        std::cerr << "  " << e["name"].get<std::string>() << ": " << e["failure"].get<std::string>()
                  << '\n';
  }
  return failed;
}

}  // namespace

int build_local(const DatasetPlan& plan, int jobs, bool quiet) {
  std::vector<int> pending;
  for (int k = 0; k < plan.count; ++k)
    if (!is_done(plan, k)) pending.push_back(k);
  int already = plan.count - int(pending.size());
  if (!quiet && already)
    std::cerr << "dataset: " << already << " environments already done, left as they are\n";
  std::mutex mutex;
  std::condition_variable changed;
  std::map<std::string, std::string> running;  // environment -> stage
  int finished = 0, failed = 0;
  std::atomic<size_t> next{0};
  auto started = std::chrono::steady_clock::now();
  auto print = [&] {
    if (quiet) return;
    double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    std::string line = "dataset: " + std::to_string(already + finished) + "/" +
                       std::to_string(plan.count) + " done, " + std::to_string(failed) + " failed";
    for (const auto& [env, stage] : running) line += "; " + env + ": " + stage;
    if (finished > 0)
      line += "; ETA " +
              format_duration(elapsed / finished * double(pending.size() - size_t(finished)));
    std::cerr << line << '\n';
  };
  std::vector<std::thread> workers;
  for (int j = 0; j < std::max(1, jobs); ++j) {
    workers.emplace_back([&] {
      for (size_t i; (i = next++) < pending.size();) {
        std::string name = environment_name(pending[i], plan.count);
        {
          std::lock_guard lock(mutex);
          running[name] = "starting";
        }
        Json status;
        try {
          status = build_environment(plan, pending[i], [&](const std::string& stage) {
            std::lock_guard lock(mutex);
            running[name] = stage;
            changed.notify_all();
          });
        } catch (const std::exception& e) {
          status = {{"status", "failed"}, {"failure", e.what()}};
        }
        std::lock_guard lock(mutex);
        running.erase(name);
        ++finished;
        failed += status.value("status", "") != "done";
        changed.notify_all();
      }
    });
  }
  {
    std::unique_lock lock(mutex);
    while (finished < int(pending.size())) {
      changed.wait_for(lock, std::chrono::seconds(10));
      print();
    }
  }
  for (auto& w : workers) w.join();
  return report(plan, quiet);
}

int build_slurm(const DatasetPlan& plan, const SlurmOptions& o) {
  if (capture("command -v sbatch || echo none") == "none")
    throw Error(
        "--executor slurm: sbatch is not on PATH (Debian: apt install slurm-client, or slurm-wlm "
        "for a whole cluster)");
  fs::path dir = fs::absolute(plan.dir);
  fs::path slurm = dir / "slurm";
  fs::create_directories(slurm);
  std::string header = "#!/bin/bash\n#SBATCH --job-name=autogdm-" + dir.filename().string() + "\n";
  if (!o.partition.empty()) header += "#SBATCH --partition=" + o.partition + "\n";
  std::string array =
      "#SBATCH --array=0-" + std::to_string(plan.count - 1) + "%" +
      std::to_string(std::max(1, o.jobs)) + "\n#SBATCH --cpus-per-task=" + std::to_string(o.cpus) +
      "\n#SBATCH --mem=" + o.memory + "\n#SBATCH --time=" + o.time +
      "\n#SBATCH --output=" + (slurm / "env-%a.out").string() +
      "\n# One environment per task: every pipeline stage, with retries; a finished one is "
      "skipped.\n"
      "exec " +
      self_path() + " dataset build-one " + dir.string() + " --index \"$SLURM_ARRAY_TASK_ID\"\n";
  write_file_atomic(slurm / "build.sbatch", header + array);
  std::string collect =
      "#SBATCH --output=" + (slurm / "collect.out").string() +
      "\n#SBATCH --time=00:30:00\n# After the array: the manifest and the card.\nexec " +
      self_path() + " dataset collect " + dir.string() + "\n";
  write_file_atomic(slurm / "collect.sbatch", header + collect);
  std::string array_id = capture("sbatch --parsable " + (slurm / "build.sbatch").string());
  array_id = array_id.substr(0, array_id.find(';'));
  std::string collect_id =
      capture("sbatch --parsable --dependency=afterany:" + array_id + (o.wait ? " --wait " : " ") +
              (slurm / "collect.sbatch").string());
  collect_id = collect_id.substr(0, collect_id.find(';'));
  std::cerr << "dataset: submitted job array " << array_id << " (" << plan.count
            << " environments, " << o.jobs << " at a time) and collect job " << collect_id
            << "\n  follow: squeue -j " << array_id << "," << collect_id
            << "; logs: " << slurm.string() << "/env-N.out; when done: autogdm dataset verify "
            << dir.string() << '\n';
  if (!o.wait) return 0;
  return report(plan, false);
}

}  // namespace autogdm
