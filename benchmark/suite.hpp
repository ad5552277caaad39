#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/pipeline/option_set.hpp"

namespace autogdm {

// A named, versioned benchmark suite (datasets/suites/NAME.yaml, docs/benchmark.md "Suites"): a
// dataset recipe (count, seed, preset, per-stage config) and a protocol (bench options), so that
// two labs running `autogdm bench --suite NAME` score on the same environments and rules.
struct Suite {
  std::string name, description;
  int version = 0;
  std::filesystem::path file;
  std::string sha256;  // of the suite file, in the report
  int count = 0;       // environments of the dev split (fixed seed: the ones to tune on)
  long long seed = 1;  // the dev split's dataset seed
  int test_count = 0;  // environments of a test split (dataset seed given at evaluation time)
  std::string preset;
  Json config;  // sections per stage, as `autogdm dataset build --config`; null when none
  std::vector<std::pair<std::string, std::string>> protocol;  // option name -> value
  // The published data: split ("dev", "test-N") -> dataset_arrays_digest of its dataset as built
  // for the suite's figures (suite file key `published`).
  std::map<std::string, std::string> published;
  std::string folder_name() const { return name + "-v" + std::to_string(version); }
  // The test split drawn from dataset seed N: NAME-vVERSION-test-N.
  std::string test_folder_name(long long test_seed) const {
    return folder_name() + "-test-" + std::to_string(test_seed);
  }
};

// Where suite files are looked for: $AUTOGDM_SUITES (':'-separated), the installed
// share/autogdm/suites next to the executable, then the source tree's datasets/suites.
std::vector<std::filesystem::path> suite_search_path();
// NAME from the search path, or a path to a .yaml file. Throws naming the file and the problem
// (an unknown key, a missing or bad value).
Suite load_suite(const std::string& name_or_path);
std::vector<Suite> list_suites();

// The suite's protocol over the bench options: a protocol option also given on the command line
// is refused (the suite fixes it), one that bench does not have is an error naming the file.
void apply_suite_protocol(const Suite& suite, OptionSet& options);

// The suite's dev split in root/NAME-vVERSION, or with test_seed >= 0 its test split of
// test_count environments from dataset seed test_seed in root/NAME-vVERSION-test-SEED: used as it
// is when complete, else built (or resumed) with `autogdm dataset build` first. Throws when it
// cannot be built, when the suite has no test split, or when the test seed is the dev split's.
std::filesystem::path ensure_suite_dataset(const Suite& suite, const std::filesystem::path& root,
                                           bool quiet, int jobs = 1, long long test_seed = -1);
// One SHA-256 over every array of a dataset, independent of how and where its files were
// written: for each environment the manifest lists as done (in its order), for gas.h5 and
// wind.h5, the SHA-256 of the occupancy, of the frame times and of each frame's values (as the
// little-endian bytes they are); the digest is the SHA-256 of that list. Two builds with equal
// arrays give equal digests even where provenance (timings, iteration counts) differs. Cached in
// DIR/.build/arrays.json against the manifest's SHA-256.
std::string dataset_arrays_digest(const std::filesystem::path& dir);

// Compares a suite split's dataset with the suite's published digest for that split: returns a
// record for the report (arrays_sha256, published_arrays_sha256, matches_published) and says it
// on stderr unless quiet.
Json compare_with_published(const Suite& suite, const std::string& split,
                            const std::filesystem::path& dir, bool quiet);

// --suite-data: a split's dataset given as a folder, or as the archive `autogdm dataset publish`
// wrote (unpacked once into root/FOLDER-published), instead of building it. It must verify
// (autogdm dataset verify), be built from the split's recipe (seed, count, preset, config) and,
// where the suite publishes the split's digest, equal the published data array for array;
// anything else is refused naming what differs. Returns the folder to score.
std::filesystem::path use_suite_data(const Suite& suite, const std::filesystem::path& root,
                                     const std::filesystem::path& data, long long test_seed,
                                     bool quiet);

// $XDG_CACHE_HOME/autogdm/suites, else ~/.cache/autogdm/suites.
std::filesystem::path default_suite_root();

}  // namespace autogdm
