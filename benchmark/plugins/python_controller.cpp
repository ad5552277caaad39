#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <mutex>

#include "python_source.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

constexpr const char* kBridgeName = "libautogdm_python.so";

// Where the bridge may be: $AUTOGDM_PYTHON_BRIDGE, beside an installed tool
// (PREFIX/bin/../lib/autogdm), then the build tree that built this tool.
std::vector<fs::path> bridge_candidates() {
  std::vector<fs::path> out;
  if (const char* given = std::getenv("AUTOGDM_PYTHON_BRIDGE"); given && *given) {
    out.emplace_back(given);
    return out;
  }
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) out.push_back(self.parent_path().parent_path() / "lib" / "autogdm" / kBridgeName);
#ifdef AUTOGDM_PYTHON_BRIDGE_BUILD
  out.emplace_back(AUTOGDM_PYTHON_BRIDGE_BUILD);
#endif
  return out;
}

PythonSourceFactory bridge(const std::string& spec) {
  static std::mutex mutex;
  static PythonSourceFactory factory = nullptr;
  std::lock_guard lock(mutex);
  if (factory) return factory;
  std::string tried, errors;
  for (const fs::path& p : bridge_candidates()) {
    tried += (tried.empty() ? "" : ", ") + p.string();
    if (!fs::exists(p)) continue;
    // Kept loaded for the life of the process: the interpreter cannot be unloaded. Global, so
    // that extension modules the controller imports (numpy, autogdm._core) find libpython's
    // symbols; the bridge itself exports only its factory.
    void* handle = dlopen(p.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (!handle) {
      errors += std::string("; ") + dlerror();
      continue;
    }
    factory = reinterpret_cast<PythonSourceFactory>(dlsym(handle, kPythonSourceFactorySymbol));
    if (factory) return factory;
    errors += "; " + p.string() + " has no " + kPythonSourceFactorySymbol;
  }
  throw Error("--controller " + spec +
              ": py: controllers need autogdm's Python bridge (libautogdm_python.so, built when "
              "pybind11 and the Python headers are installed: scripts/setup.sh); looked in " +
              tried + errors);
}

}  // namespace

std::shared_ptr<const PythonControllerSource> load_python_controller(
    const std::string& spec, const std::string& file, const std::string& class_name) {
  if (!fs::exists(file)) throw Error("--controller " + spec + ": " + file + ": no such file");
  PythonSourceFactory factory = bridge(spec);
  std::string error;
  PythonControllerSource* source = factory(fs::absolute(file).c_str(), class_name.c_str(), &error);
  if (!source) throw Error("--controller " + spec + ": " + error);
  return std::shared_ptr<const PythonControllerSource>(source);
}

}  // namespace autogdm
