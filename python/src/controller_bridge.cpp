// libautogdm_python.so: runs py: controllers inside autogdm bench and evolve (docs/python.md).
// Loaded by benchmark/plugins/python_controller.cpp with dlopen; embeds the interpreter.
#include <pybind11/embed.h>

#include <fstream>
#include <mutex>

#include "observations.hpp"
#include "plugins/python_source.hpp"

namespace py = pybind11;

namespace autogdm::python {
namespace {

// The interpreter, started once, without its signal handlers (bench keeps its own SIGINT
// handling), with the GIL released so any thread can take it.
void ensure_interpreter() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (Py_IsInitialized()) return;
    py::initialize_interpreter(false);
#ifdef AUTOGDM_PYTHON_PACKAGE_BUILD
    {
      // So that `import autogdm` finds this build's package when it is not installed.
      py::module_ sys = py::module_::import("sys");
      py::list path = sys.attr("path");
      path.append(AUTOGDM_PYTHON_PACKAGE_BUILD);
    }
#endif
    PyEval_SaveThread();
  });
}

// The exception being handled as "Type: message" and its whole traceback.
std::pair<std::string, std::string> describe(py::error_already_set& e) {
  std::string summary = e.what();
  std::string trace;
  try {
    py::module_ tb = py::module_::import("traceback");
    py::list lines = tb.attr("format_exception")(e.type(), e.value(), e.trace());
    for (py::handle l : lines) trace += py::str(l).cast<std::string>();
    py::list last = tb.attr("format_exception_only")(e.type(), e.value());
    summary.clear();
    for (py::handle l : last) summary += py::str(l).cast<std::string>();
    while (!summary.empty() && summary.back() == '\n') summary.pop_back();
  } catch (...) {
  }
  return {summary, trace};
}

class Source;

class PyController : public Controller {
 public:
  PyController(const Source& source, py::object instance, std::filesystem::path log)
      : source_(source), instance_(std::move(instance)), log_(std::move(log)) {
    step_ = instance_.attr("step");
    if (py::hasattr(instance_, "begin")) begin_ = instance_.attr("begin");
    if (py::hasattr(instance_, "end")) end_ = instance_.attr("end");
  }
  ~PyController() override {
    py::gil_scoped_acquire gil;
    arrays_.reset();
    step_ = py::object();
    begin_ = py::object();
    end_ = py::object();
    instance_ = py::object();
  }

  void begin(const RunInfo& info) override {
    py::gil_scoped_acquire gil;
    guarded("begin", [&] {
      arrays_ = std::make_unique<ObservationArrays>(info.agents, info.has_wind);
      if (!begin_) return;
      begin_(run_info_dict(info));
    });
  }

  void step(std::span<const Observation> obs, std::span<Command> commands) override {
    py::gil_scoped_acquire gil;
    guarded("step", [&] {
      arrays_->fill(obs);
      py::object answer = step_(arrays_->dict());
      read_commands(answer, commands, who("step"));
    });
  }

  void end() override {
    if (!end_) return;
    py::gil_scoped_acquire gil;
    guarded("end", [&] { end_(); });
  }

 private:
  std::string who(const char* method) const;

  template <class F>
  void guarded(const char* method, F&& f) {
    try {
      f();
    } catch (py::error_already_set& e) {
      auto [summary, trace] = describe(e);
      std::string where;
      if (!log_.empty()) {
        std::error_code ec;
        std::filesystem::create_directories(log_.parent_path(), ec);
        std::ofstream out(log_, std::ios::app);
        out << trace;
        if (out) where = " (traceback in " + log_.string() + ")";
      }
      // The traceback's last frame: where in the user's file it happened.
      std::string at;
      size_t pos = trace.rfind("  File \"");
      if (pos != std::string::npos) {
        size_t eol = trace.find('\n', pos);
        at = " at" + trace.substr(pos + 6, eol - pos - 6);
      }
      throw ControllerFailure(who(method) + " raised " + summary + at + where);
    } catch (const ControllerFailure&) {
      throw;
    } catch (const std::exception& e) {
      throw ControllerFailure(who(method) + ": " + e.what());
    }
  }

  const Source& source_;
  py::object instance_, step_, begin_, end_;
  std::unique_ptr<ObservationArrays> arrays_;
  std::filesystem::path log_;
};

class Source : public PythonControllerSource {
 public:
  Source(std::filesystem::path file, std::string class_name)
      : file_(std::move(file)), class_name_(std::move(class_name)) {
    py::gil_scoped_acquire gil;
    py::module_ util = py::module_::import("importlib.util");
    static int count = 0;
    std::string module_name = "autogdm_py_controller_" + std::to_string(count++);
    py::object spec = util.attr("spec_from_file_location")(module_name, file_.string());
    if (spec.is_none()) throw Error(file_.string() + ": Python cannot load this file");
    module_ = util.attr("module_from_spec")(spec);
    py::module_::import("sys").attr("modules")[module_name.c_str()] = module_;
    spec.attr("loader").attr("exec_module")(module_);
    if (class_name_.empty()) {
      // The one class defined in the file with a step method.
      std::vector<std::string> found;
      py::dict names = module_.attr("__dict__");
      for (auto item : names) {
        py::handle v = item.second;
        if (py::isinstance<py::type>(v) && py::hasattr(v, "step") &&
            py::str(v.attr("__module__")).cast<std::string>() == module_name)
          found.push_back(py::str(item.first).cast<std::string>());
      }
      if (found.size() != 1) {
        std::string list;
        for (const std::string& f : found) list += (list.empty() ? "" : ", ") + f;
        throw Error(file_.string() + ": " +
                    (found.empty() ? "defines no class with a step method"
                                   : "defines several classes with a step method (" + list +
                                         "): name one, py:FILE.py:CLASS"));
      }
      class_name_ = found[0];
    }
    if (!py::hasattr(module_, class_name_.c_str()))
      throw Error(file_.string() + ": has no class " + class_name_);
    class_ = module_.attr(class_name_.c_str());
    if (!py::hasattr(class_, "step"))
      throw Error(file_.string() + ": " + class_name_ + " has no step(observation) method");
    if (py::hasattr(class_, "parameters")) {
      py::object declared = class_.attr("parameters");
      std::string text = py::module_::import("json").attr("dumps")(declared).cast<std::string>();
      Json list = Json::parse(text);
      if (!list.is_array())
        throw Error(file_.string() + ": " + class_name_ +
                    ".parameters must be a list of {name, default, min, max}");
      for (const Json& p : list) {
        if (!p.is_object() || !p.contains("name") || !p["name"].is_string() ||
            !p.contains("default") || !p["default"].is_number())
          throw Error(file_.string() + ": " + class_name_ + ".parameters: " + p.dump() +
                      " needs a name and a numeric default");
        ParamSpec s;
        s.name = p["name"];
        s.default_value = p["default"];
        s.min = p.value("min", s.default_value);
        s.max = p.value("max", s.default_value);
        s.help = p.value("help", "");
        s.evolve = p.value("evolve", true);
        if (s.min > s.max || s.default_value < s.min || s.default_value > s.max)
          throw Error(file_.string() + ": " + class_name_ + ".parameters: " + s.name +
                      ": the default must lie in [min, max]");
        params_.push_back(s);
      }
    }
  }
  ~Source() override {
    py::gil_scoped_acquire gil;
    class_ = py::object();
    module_ = py::object();
  }

  const std::vector<ParamSpec>& parameters() const override { return params_; }
  const std::string& class_name() const override { return class_name_; }
  const std::filesystem::path& file() const override { return file_; }

  std::unique_ptr<Controller> make(const std::string& params_json,
                                   const std::filesystem::path& log) const override {
    py::gil_scoped_acquire gil;
    Json given = Json::parse(params_json);
    py::dict params;
    for (const ParamSpec& p : params_) params[p.name.c_str()] = p.default_value;
    py::object loads = py::module_::import("json").attr("loads");
    if (given.is_object())
      for (auto& [k, v] : given.items()) params[k.c_str()] = loads(v.dump());
    py::object instance;
    try {
      // __init__(self, params), or no __init__ at all.
      py::object object_init = py::module_::import("builtins").attr("object").attr("__init__");
      py::object init = class_.attr("__init__");
      instance = init.is(object_init) ? class_() : class_(params);
    } catch (py::error_already_set& e) {
      throw ControllerFailure(class_name_ + "(params) raised " + describe(e).first);
    }
    return std::make_unique<PyController>(*this, std::move(instance), log);
  }

 private:
  std::filesystem::path file_;
  std::string class_name_;
  py::object module_, class_;
  std::vector<ParamSpec> params_;
};

std::string PyController::who(const char* method) const {
  return "py:" + source_.file().filename().string() + " " + source_.class_name() + "." + method;
}

}  // namespace
}  // namespace autogdm::python

extern "C" __attribute__((visibility("default"))) autogdm::PythonControllerSource*
autogdm_python_controller_source(const char* file, const char* class_name, std::string* error) {
  try {
    autogdm::python::ensure_interpreter();
    try {
      return new autogdm::python::Source(file, class_name);
    } catch (py::error_already_set& e) {
      py::gil_scoped_acquire gil;
      *error = std::string(file) + ": " + autogdm::python::describe(e).first;
      return nullptr;
    }
  } catch (const std::exception& e) {
    *error = e.what();
    return nullptr;
  }
}
