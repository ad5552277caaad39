#pragma once

// py: controllers: a Python class run inside the bench process (docs/python.md). The interpreter
// lives in a separate library (libautogdm_python.so, built from python/src/controller_bridge.cpp)
// that bench loads with dlopen the first time a py: spec is parsed, so the tools do not depend on
// libpython unless a py: controller is used.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "../controller.hpp"
#include "../controllers/params.hpp"

namespace autogdm {

// One Python file and class, loaded and checked.
class PythonControllerSource {
 public:
  virtual ~PythonControllerSource() = default;
  virtual const std::vector<ParamSpec>& parameters() const = 0;
  virtual const std::string& class_name() const = 0;
  virtual const std::filesystem::path& file() const = 0;
  // A fresh instance for one run: cls(params) with params the declared defaults overlaid with
  // params_json. An exception in Python becomes ControllerFailure; its traceback is also written
  // to `log` when that is not empty.
  virtual std::unique_ptr<Controller> make(const std::string& params_json,
                                           const std::filesystem::path& log) const = 0;
};

// The bridge's one exported function (C linkage, C++ types: bridge and tools are built together).
// Returns nullptr and sets *error when the file or class cannot be used.
using PythonSourceFactory = PythonControllerSource* (*)(const char* file, const char* class_name,
                                                        std::string* error);
inline constexpr const char* kPythonSourceFactorySymbol = "autogdm_python_controller_source";

// Loads the bridge (once) and the file's class; throws Error naming the spec.
std::shared_ptr<const PythonControllerSource> load_python_controller(const std::string& spec,
                                                                     const std::string& file,
                                                                     const std::string& class_name);

}  // namespace autogdm
