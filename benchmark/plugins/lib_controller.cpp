#include "lib_controller.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>

#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace fs = std::filesystem;

PluginLibrary::PluginLibrary(const fs::path& path) : path_(path) {
  if (!fs::exists(path)) throw Error(path.string() + ": no such controller plug-in library");
  handle_ = dlopen(fs::absolute(path).c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle_) throw Error(path.string() + ": cannot load the plug-in: " + dlerror());
  using Entry = const autogdm_controller_api* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle_, "autogdm_controller"));
  if (!entry) {
    dlclose(handle_);
    throw Error(
        path.string() +
        ": exports no autogdm_controller() (see benchmark/include/autogdm/controller_abi.h)");
  }
  api_ = entry();
  std::string problem;
  if (!api_)
    problem = "autogdm_controller() returned NULL";
  else if (api_->abi_version != AUTOGDM_CONTROLLER_ABI_VERSION)
    problem = "built for controller ABI version " + std::to_string(api_->abi_version) +
              ", this autogdm speaks version " + std::to_string(AUTOGDM_CONTROLLER_ABI_VERSION);
  else if (!api_->create || !api_->step || !api_->destroy)
    problem = "its table lacks create, step or destroy";
  if (!problem.empty()) {
    dlclose(handle_);
    throw Error(path.string() + ": " + problem);
  }
}

PluginLibrary::~PluginLibrary() {
  if (handle_) dlclose(handle_);
}

std::vector<ParamSpec> PluginLibrary::parameters() const {
  if (!api_->parameters_json) return {};
  Json j;
  try {
    j = Json::parse(api_->parameters_json);
  } catch (const Json::exception& e) {
    throw Error(path_.string() + ": parameters_json is not valid JSON: " + e.what());
  }
  return param_specs_from_json(j, path_.string() + " parameters_json");
}

namespace {

void on_step_alarm(int) {
  const char message[] = "autogdm: plug-in step exceeded its time limit\n";
  ssize_t ignored = write(2, message, sizeof message - 1);
  (void)ignored;
  _exit(124);
}

void arm_alarm(double seconds) {
  itimerval timer{};
  timer.it_value.tv_sec = time_t(seconds);
  timer.it_value.tv_usec = suseconds_t((seconds - std::floor(seconds)) * 1e6);
  setitimer(ITIMER_REAL, &timer, nullptr);
}

}  // namespace

LibController::LibController(std::shared_ptr<const PluginLibrary> library, std::string params_json,
                             double step_timeout)
    : library_(std::move(library)),
      params_json_(std::move(params_json)),
      step_timeout_(step_timeout) {
  if (step_timeout_ > 0) signal(SIGALRM, on_step_alarm);
}

LibController::~LibController() {
  release();
}

void LibController::release() {
  if (state_) library_->api().destroy(state_);
  state_ = nullptr;
}

void LibController::begin(const RunInfo& info) {
  release();
  autogdm_run_info c{};
  c.agents = info.agents;
  c.dt = info.dt;
  c.speed = info.speed;
  c.run_length = info.run_length;
  c.laser_range = info.laser_range;
  c.seed = info.seed;
  c.has_wind = info.has_wind;
  c.params_json = params_json_.c_str();
  char error[512] = "";
  if (step_timeout_ > 0) arm_alarm(step_timeout_);
  state_ = library_->api().create(&c, error, sizeof error);
  if (step_timeout_ > 0) arm_alarm(0);
  if (!state_) {
    throw ControllerFailure(library_->path().string() +
                            ": create() failed: " + (error[0] ? std::string(error) : "no message"));
  }
  obs_.assign(size_t(info.agents), autogdm_observation{});
  neighbours_.assign(size_t(info.agents), {});
  commands_.assign(size_t(info.agents), autogdm_command{});
}

void LibController::step(std::span<const Observation> observations, std::span<Command> commands) {
  for (size_t a = 0; a < observations.size(); ++a) {
    const Observation& o = observations[a];
    autogdm_observation& c = obs_[a];
    c.agent = o.agent;
    c.crashed = o.crashed;
    c.t = o.t;
    c.x = o.position.x;
    c.y = o.position.y;
    c.vx = o.velocity.x;
    c.vy = o.velocity.y;
    for (int k = 0; k < 4; ++k) c.laser[k] = o.laser[k];
    c.gas = o.gas;
    c.has_wind = o.has_wind;
    c.wind[0] = o.wind.x;
    c.wind[1] = o.wind.y;
    neighbours_[a].clear();
    for (const Neighbour& n : o.neighbours)
      neighbours_[a].push_back({n.id, n.position.x, n.position.y, n.gas});
    c.neighbour_count = int32_t(neighbours_[a].size());
    c.neighbours = neighbours_[a].data();
    commands_[a] = {0, 0};
  }
  char error[512] = "";
  if (step_timeout_ > 0) arm_alarm(step_timeout_);
  int rc = library_->api().step(state_, obs_.data(), int32_t(obs_.size()), commands_.data(), error,
                                sizeof error);
  if (step_timeout_ > 0) arm_alarm(0);
  if (rc != 0) {
    throw ControllerFailure(library_->path().string() + ": step() at t = " +
                            format_number(observations.empty() ? 0 : observations[0].t) +
                            " s returned " + std::to_string(rc) + ": " +
                            (error[0] ? std::string(error) : "no message"));
  }
  for (size_t a = 0; a < commands.size(); ++a)
    commands[a].velocity = {commands_[a].vx, commands_[a].vy};
}

IsolatedOutcome run_isolated(const std::function<std::string()>& work, double timeout_s,
                             double step_timeout_s) {
  IsolatedOutcome out;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0)
    throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
  pid_t pid = fork();
  if (pid < 0) throw Error(std::string("cannot fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Keep only the result pipe: a pipe end inherited from another thread's child or plug-in
    // process would hold that one open (its reader would wait for this child to end).
    if (fds[1] != 3) {
      dup2(fds[1], 3);
      fds[1] = 3;
    }
    close_range(4, ~0U, 0);
    int status = 0;
    std::string text;
    try {
      text = "R" + work();
    } catch (const std::exception& e) {
      text = std::string("E") + e.what();
      status = 3;
    }
    const char* p = text.data();
    size_t left = text.size();
    while (left > 0) {
      ssize_t n = write(fds[1], p, left);
      if (n <= 0) _exit(4);
      p += n;
      left -= size_t(n);
    }
    _exit(status);
  }
  close(fds[1]);
  auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  std::string received;
  bool timed_out = false;
  char buffer[65536];
  for (;;) {
    auto left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    int ready = poll(&p, 1, int(std::min(left * 1000 + 1, 1e9)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;
    ssize_t n = read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    received.append(buffer, size_t(n));
  }
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    out.failure = "the run outlived its limit of " + format_number(timeout_s) + " s and was killed";
  } else if (WIFSIGNALED(status)) {
    int sig = WTERMSIG(status);
    out.failure = "the plug-in crashed: killed by signal " + std::to_string(sig) + " (" +
                  strsignal(sig) + ")";
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 124) {
    out.failure =
        "a step took longer than " + format_number(step_timeout_s) + " s (the per-step limit)";
  } else if (!received.empty() && received[0] == 'E') {
    out.failure = received.substr(1);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !received.empty() &&
             received[0] == 'R') {
    out.ok = true;
    out.text = received.substr(1);
  } else {
    out.failure = "the plug-in's process exited with status " +
                  std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                  " before finishing the run";
  }
  return out;
}

}  // namespace autogdm
