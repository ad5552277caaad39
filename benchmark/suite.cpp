#include "suite.hpp"

#include <algorithm>
#include <cstdlib>
#include <set>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/child_process.hpp"
#include "autogdm/pipeline/yaml_json.hpp"

#ifndef AUTOGDM_SOURCE_SUITES
#define AUTOGDM_SOURCE_SUITES ""
#endif

namespace fs = std::filesystem;

namespace autogdm {
namespace {

fs::path self_dir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self.parent_path();
}

void only_keys(const Json& node, const std::set<std::string>& allowed, const std::string& where) {
  if (!node.is_object()) throw Error(where + " must be a map");
  for (const auto& item : node.items()) {
    if (!allowed.count(item.key())) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw Error(where + ": unknown key '" + item.key() + "' (allowed: " + list + ")");
    }
  }
}

// A scalar of the suite file (YAML scalars arrive as strings).
std::string scalar(const Json& node, const std::string& key, const std::string& where) {
  if (!node.contains(key) || !node[key].is_string())
    throw Error(where + ": '" + key + "' must be a single value");
  return node[key].get<std::string>();
}

long long integer(const Json& node, const std::string& key, const std::string& where) {
  std::string text = scalar(node, key, where);
  try {
    size_t used = 0;
    long long v = std::stoll(text, &used);
    if (used == text.size()) return v;
  } catch (const std::exception&) {
  }
  throw Error(where + ": '" + key + "' must be a whole number, not '" + text + "'");
}

// Done environments in a dataset's manifest; -1 when there is none.
int done_environments(const fs::path& dir) {
  fs::path manifest = dir / "manifest.json";
  if (!fs::exists(manifest)) return -1;
  Json m = read_json_file(manifest);
  return m.value("done", 0);
}

}  // namespace

std::vector<fs::path> suite_search_path() {
  std::vector<fs::path> path;
  if (const char* env = std::getenv("AUTOGDM_SUITES")) {
    std::string text = env;
    for (size_t start = 0; start <= text.size();) {
      size_t end = text.find(':', start);
      if (end == std::string::npos) end = text.size();
      if (end > start) path.emplace_back(text.substr(start, end - start));
      start = end + 1;
    }
  }
  fs::path self = self_dir();
  if (!self.empty()) path.push_back(self.parent_path() / "share" / "autogdm" / "suites");
  if (std::strlen(AUTOGDM_SOURCE_SUITES)) path.emplace_back(AUTOGDM_SOURCE_SUITES);
  return path;
}

Suite load_suite(const std::string& name_or_path) {
  fs::path file;
  bool is_path =
      name_or_path.find('/') != std::string::npos || fs::path(name_or_path).extension() == ".yaml";
  if (is_path) {
    file = name_or_path;
    if (!fs::exists(file)) throw Error(file.string() + ": no such suite file");
  } else {
    std::string searched;
    for (const fs::path& dir : suite_search_path()) {
      searched += (searched.empty() ? "" : ", ") + dir.string();
      if (fs::exists(dir / (name_or_path + ".yaml"))) {
        file = dir / (name_or_path + ".yaml");
        break;
      }
    }
    if (file.empty())
      throw Error("no suite '" + name_or_path + "' (looked in " + searched +
                  "; autogdm bench --list-suites)");
  }
  const std::string where = file.string();
  Json root = yaml_file_to_json(file);
  only_keys(root, {"suite", "version", "description", "dataset", "protocol", "published"}, where);
  for (const char* key : {"suite", "version", "dataset", "protocol"})
    if (!root.contains(key))
      throw Error(where + ": a suite needs suite, version, dataset and protocol; '" + key +
                  "' is missing");
  Suite s;
  s.file = file;
  s.sha256 = sha256_file_hex(file);
  s.name = scalar(root, "suite", where);
  s.version = int(integer(root, "version", where));
  s.description = root.contains("description") ? scalar(root, "description", where) : "";
  const Json& d = root["dataset"];
  only_keys(d, {"count", "seed", "preset", "config", "test_count"}, where + ": dataset");
  s.count = int(integer(d, "count", where + ": dataset"));
  if (d.contains("test_count")) s.test_count = int(integer(d, "test_count", where + ": dataset"));
  if (s.test_count < 0) throw Error(where + ": dataset test_count must be 0 or more");
  s.seed = d.contains("seed") ? integer(d, "seed", where + ": dataset") : 1;
  s.preset = d.contains("preset") ? scalar(d, "preset", where + ": dataset") : "";
  if (d.contains("config")) {
    if (!d["config"].is_object()) throw Error(where + ": dataset config must be a map of stages");
    s.config = d["config"];
  }
  const Json& p = root["protocol"];
  if (!p.is_object()) throw Error(where + ": protocol must be a map of bench options");
  for (const auto& item : p.items())
    s.protocol.push_back({item.key(), scalar(p, item.key(), where + ": protocol")});
  if (root.contains("published")) {
    const Json& pub = root["published"];
    if (!pub.is_object()) throw Error(where + ": published must be a map of split -> SHA-256");
    for (const auto& item : pub.items()) {
      std::string sha = scalar(pub, item.key(), where + ": published");
      if (sha.size() != 64 || sha.find_first_not_of("0123456789abcdef") != std::string::npos)
        throw Error(where + ": published " + item.key() + " must be a SHA-256 (64 hex digits)");
      s.published[item.key()] = sha;
    }
  }
  if (s.name.empty() || s.name.find('/') != std::string::npos)
    throw Error(where + ": the suite's name must be a plain word");
  if (s.version < 0) throw Error(where + ": version must be 0 or more");
  if (s.count < 1) throw Error(where + ": dataset count must be at least 1");
  return s;
}

std::vector<Suite> list_suites() {
  std::vector<Suite> suites;
  std::set<std::string> seen;
  for (const fs::path& dir : suite_search_path()) {
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(dir))
      if (entry.path().extension() == ".yaml") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      if (seen.count(f.stem().string())) continue;  // the first on the path wins, as for load
      seen.insert(f.stem().string());
      suites.push_back(load_suite(f.string()));
    }
  }
  return suites;
}

void apply_suite_protocol(const Suite& s, OptionSet& o) {
  for (const auto& [name, value] : s.protocol) {
    if (!o.has(name))
      throw Error(s.file.string() + ": protocol key '" + name + "' is not an option of bench");
    if (o.source(name) == OptionSource::kCommandLine)
      throw Error(option_flag(name) + " is fixed by suite " + s.name + " version " +
                  std::to_string(s.version) + " (" + s.file.string() +
                  "); drop it, or run without --suite");
    o.set_text(name, value, OptionSource::kConfig);
  }
}

std::string dataset_arrays_digest(const fs::path& dir) {
  const fs::path manifest = dir / "manifest.json";
  if (!fs::exists(manifest)) throw Error(manifest.string() + ": missing; not a built dataset");
  const std::string manifest_sha = sha256_file_hex(manifest);
  const fs::path cache = dir / ".build" / "arrays.json";
  if (fs::exists(cache)) {
    try {
      Json c = read_json_file(cache);
      if (c.value("manifest_sha256", "") == manifest_sha) return c.at("digest");
    } catch (const std::exception&) {
    }
  }
  Json m = read_json_file(manifest);
  std::string list;
  for (const Json& e : m.value("environments", Json::array())) {
    if (e.value("status", "") != "done") continue;
    const std::string name = e.value("name", "");
    for (const char* field : {"gas.h5", "wind.h5"}) {
      fs::path file = dir / name / field;
      if (!fs::exists(file)) continue;
      FieldFile f(file);
      const std::vector<uint8_t>& occupancy = f.meta().occupancy;
      list += name + "/" + field + " occupancy " +
              sha256_hex({reinterpret_cast<const char*>(occupancy.data()), occupancy.size()}) +
              "\n";
      const std::vector<double>& times = f.times();
      list += name + "/" + field + " times " +
              sha256_hex({reinterpret_cast<const char*>(times.data()), times.size() * 8}) + "\n";
      for (size_t k = 0; k < f.frame_count(); ++k) {
        std::vector<float> frame = f.read_frame(k);
        list += name + "/" + field + " frame " + std::to_string(k) + " " +
                sha256_hex({reinterpret_cast<const char*>(frame.data()), frame.size() * 4}) + "\n";
      }
    }
  }
  std::string digest = sha256_hex(list);
  std::error_code ec;
  fs::create_directories(cache.parent_path(), ec);
  try {
    write_json_file(cache, {{"manifest_sha256", manifest_sha}, {"digest", digest}});
  } catch (const std::exception&) {
  }
  return digest;
}

Json compare_with_published(const Suite& s, const std::string& split, const fs::path& dir,
                            bool quiet) {
  std::string digest = dataset_arrays_digest(dir);
  Json record = {{"arrays_sha256", digest}};
  auto it = s.published.find(split);
  if (it == s.published.end()) {
    if (!quiet)
      std::fprintf(stderr,
                   "bench: suite %s version %d: no published data for the %s split to compare "
                   "with (arrays SHA-256 %s)\n",
                   s.name.c_str(), s.version, split.c_str(), digest.substr(0, 12).c_str());
    return record;
  }
  record["published_arrays_sha256"] = it->second;
  record["matches_published"] = it->second == digest;
  if (!quiet) {
    if (it->second == digest)
      std::fprintf(stderr,
                   "bench: suite %s version %d: the %s split's data equal the published "
                   "data array for array (SHA-256 %s)\n",
                   s.name.c_str(), s.version, split.c_str(), digest.substr(0, 12).c_str());
    else
      std::fprintf(stderr,
                   "bench: suite %s version %d: the %s split's data differ from the published "
                   "data (arrays SHA-256 %s, published %s): a build on another machine can differ "
                   "in the wind's last digits, and the scores by about their noise "
                   "(docs/benchmark.md, \"Across machines\"); --suite-data ARCHIVE scores the "
                   "published data themselves\n",
                   s.name.c_str(), s.version, split.c_str(), digest.substr(0, 12).c_str(),
                   it->second.substr(0, 12).c_str());
  }
  return record;
}

fs::path use_suite_data(const Suite& s, const fs::path& root, const fs::path& data,
                        long long test_seed, bool quiet) {
  const bool test = test_seed >= 0;
  const std::string split = test ? "test-" + std::to_string(test_seed) : "dev";
  const std::string folder = test ? s.test_folder_name(test_seed) : s.folder_name();
  std::string autogdm = (self_dir() / "autogdm").string();
  if (!fs::exists(autogdm)) autogdm = "autogdm";
  fs::path dir = data;
  if (!fs::is_directory(data)) {
    if (!fs::is_regular_file(data))
      throw Error("--suite-data " + data.string() + ": no such folder or archive");
    // The published archive: NAME/ inside a tar through zstd, unpacked once beside the builds.
    dir = root / (folder + "-published");
    if (!fs::exists(dir / "manifest.json")) {
      fs::path unpack = root / (folder + "-published.unpacking");
      std::error_code ec;
      fs::remove_all(unpack, ec);
      fs::create_directories(unpack);
      if (!quiet) std::fprintf(stderr, "bench: unpacking %s into %s\n", data.c_str(), dir.c_str());
      int rc = run_child({"tar", "--zstd", "-xf", data.string(), "-C", unpack.string()});
      std::vector<fs::path> tops;
      for (const auto& e : fs::directory_iterator(unpack, ec))
        if (e.is_directory()) tops.push_back(e.path());
      if (rc != 0 || tops.size() != 1)
        throw Error("--suite-data " + data.string() +
                    ": not an archive of one dataset as autogdm dataset publish writes (tar "
                    "exited " +
                    std::to_string(rc) + ")");
      fs::remove_all(dir, ec);
      fs::rename(tops[0], dir);
      fs::remove_all(unpack, ec);
    }
  }
  if (run_child({autogdm, "dataset", "verify", dir.string()}) != 0)
    throw Error("--suite-data " + data.string() + ": " + dir.string() +
                " does not verify (autogdm dataset verify names each bad file); nothing scored");
  Json plan = read_json_file(dir / "dataset.json");
  const long long want_seed = test ? test_seed : s.seed;
  const int want_count = test ? s.test_count : s.count;
  Json want_config = s.config.is_null() ? Json::object() : s.config;
  std::string differs;
  if (plan.value("seed", -1LL) != want_seed)
    differs = "its seed";
  else if (plan.value("count", -1) != want_count)
    differs = "its count";
  else if (plan.value("preset", std::string()) != s.preset)
    differs = "its preset";
  else if (plan.value("config", Json::object()) != want_config)
    differs = "its config";
  if (!differs.empty())
    throw Error("--suite-data " + data.string() + ": not suite " + s.name + " version " +
                std::to_string(s.version) + "'s " + split + " split (" + differs +
                " differs from the suite file's recipe)");
  Json compared = compare_with_published(s, split, dir, true);
  if (compared.contains("matches_published") && !compared["matches_published"].get<bool>())
    throw Error("--suite-data " + data.string() + ": its arrays (SHA-256 " +
                compared["arrays_sha256"].get<std::string>().substr(0, 12) +
                ") are not the published data of suite " + s.name + " version " +
                std::to_string(s.version) + "'s " + split + " split (" +
                compared["published_arrays_sha256"].get<std::string>().substr(0, 12) + ")");
  if (!quiet)
    std::fprintf(stderr, "bench: suite %s version %d: %s split from %s (verified)\n",
                 s.name.c_str(), s.version, split.c_str(), dir.c_str());
  return dir;
}

fs::path default_suite_root() {
  if (const char* cache = std::getenv("XDG_CACHE_HOME"); cache && *cache)
    return fs::path(cache) / "autogdm" / "suites";
  const char* home = std::getenv("HOME");
  return fs::path(home && *home ? home : "/tmp") / ".cache" / "autogdm" / "suites";
}

fs::path ensure_suite_dataset(const Suite& s, const fs::path& root, bool quiet, int jobs,
                              long long test_seed) {
  const bool test = test_seed >= 0;
  if (test && s.test_count < 1)
    throw Error(s.file.string() + ": suite " + s.name + " version " + std::to_string(s.version) +
                " has no test split (dataset test_count)");
  if (test && test_seed == s.seed)
    throw Error("--test-seed " + std::to_string(test_seed) + " is the seed of suite " + s.name +
                "'s dev split: a test split must be other environments");
  const int count = test ? s.test_count : s.count;
  const long long seed = test ? test_seed : s.seed;
  const std::string split =
      test ? "test split (seed " + std::to_string(test_seed) + ")" : "dev split";
  fs::path dir = root / (test ? s.test_folder_name(test_seed) : s.folder_name());
  if (done_environments(dir) == count) {
    if (!quiet)
      std::fprintf(stderr, "bench: suite %s version %d: %s %s ready\n", s.name.c_str(), s.version,
                   split.c_str(), dir.c_str());
    return dir;
  }
  fs::create_directories(root);
  std::vector<std::string> args = {(self_dir() / "autogdm").string(),
                                   "dataset",
                                   "build",
                                   "--out",
                                   dir.string(),
                                   "--count",
                                   std::to_string(count),
                                   "--seed",
                                   std::to_string(seed),
                                   "--jobs",
                                   std::to_string(jobs)};
  if (!fs::exists(args[0])) args[0] = "autogdm";
  if (!s.preset.empty()) args.insert(args.end(), {"--preset", s.preset});
  if (!s.config.is_null()) {
    fs::path config = dir.string() + ".config.yaml";
    write_file_atomic(config, json_to_yaml(s.config) + "\n");
    args.insert(args.end(), {"--config", config.string()});
  }
  if (quiet) args.push_back("--quiet");
  if (!quiet)
    std::fprintf(stderr, "bench: suite %s version %d: building its %s in %s (%d environments)\n",
                 s.name.c_str(), s.version, split.c_str(), dir.c_str(), count);
  int rc = run_child(args);  // stdout onto stderr: bench keeps stdout for its table
  int done = done_environments(dir);
  if (rc != 0 || done != count) {
    throw Error(
        "suite " + s.name + ": its dataset in " + dir.string() + " could not be built (" +
        (rc ? "autogdm dataset build exited " + std::to_string(rc)
            : std::to_string(done) + " of " + std::to_string(count) + " environments done") +
        "; " + (dir / "manifest.json").string() +
        " says why); nothing was scored. Run the same command again to resume.");
  }
  return dir;
}

}  // namespace autogdm
