#include "lib_controller.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <mutex>

#include "autogdm/formats/number_format.hpp"
#include "host_mailbox.hpp"
#include "host_protocol.hpp"

extern char** environ;

namespace autogdm {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

Clock::time_point after(double seconds) {
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(std::min(seconds, 1e7)));
}

// A pipe's end moved above the standard descriptors, close-on-exec.
int high_fd(int fd) {
  int moved = fcntl(fd, F_DUPFD_CLOEXEC, 10);
  close(fd);
  if (moved < 0) throw Error(std::string("cannot duplicate a pipe: ") + std::strerror(errno));
  return moved;
}

constexpr double kProbeTimeout = 20;  // seconds to load a library when a spec is parsed

}  // namespace

fs::path plugin_host_path() {
  if (const char* given = std::getenv("AUTOGDM_PLUGIN_HOST"); given && *given) return given;
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && fs::exists(self.parent_path() / "autogdm-plugin-host"))
    return self.parent_path() / "autogdm-plugin-host";
#ifdef AUTOGDM_PLUGIN_HOST_BUILD
  if (fs::exists(AUTOGDM_PLUGIN_HOST_BUILD)) return AUTOGDM_PLUGIN_HOST_BUILD;
#endif
  throw Error("autogdm-plugin-host is missing beside " + self.string() +
              " (lib: plug-ins run in it; reinstall autogdm)");
}

std::string confinement_gaps() {
  static std::once_flag once;
  static std::string gaps;
  std::call_once(once, [] {
    std::string command = "'" + plugin_host_path().string() + "' --check";
    FILE* p = popen(command.c_str(), "r");
    if (!p) {
      gaps = "cannot run autogdm-plugin-host --check";
      return;
    }
    char buffer[4096];
    while (size_t n = fread(buffer, 1, sizeof buffer, p)) gaps.append(buffer, n);
    if (pclose(p) != 0) gaps = "autogdm-plugin-host --check failed";
    while (!gaps.empty() && (gaps.back() == '\n' || gaps.back() == ' ')) gaps.pop_back();
  });
  return gaps;
}

PluginHost::PluginHost(const fs::path& library, const fs::path& log, const ProcessLimits& limits,
                       double start_timeout_s)
    : library_(library), log_(log) {
  ignore_plugin_signals();
  fs::path host = plugin_host_path();
  int requests[2], answers[2];
  if (pipe2(requests, O_CLOEXEC) != 0 || pipe2(answers, O_CLOEXEC) != 0)
    throw Error(std::string("cannot create pipes: ") + std::strerror(errno));
  for (int* fd : {&requests[0], &requests[1], &answers[0], &answers[1]}) *fd = high_fd(*fd);
  int log_fd = -1;
  if (!log_.empty()) {
    std::error_code ec;
    fs::create_directories(log_.parent_path(), ec);
    log_fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  if (log_fd < 0) log_fd = open("/dev/null", O_WRONLY | O_CLOEXEC);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, log_fd, 1);
  posix_spawn_file_actions_adddup2(&actions, log_fd, 2);
  posix_spawn_file_actions_adddup2(&actions, requests[0], 3);
  posix_spawn_file_actions_adddup2(&actions, answers[1], 4);
  // The shared memory for the run's messages (host_mailbox.hpp) as descriptor 5; without it (no
  // memfd here, or AUTOGDM_PLUGIN_PIPES=1 to compare) the pipes carry everything.
  const char* pipes_only = std::getenv("AUTOGDM_PLUGIN_PIPES");
  int mailbox_fd = pipes_only && std::string(pipes_only) == "1"
                       ? -1
                       : memfd_create("autogdm-mailbox", MFD_CLOEXEC);
  if (mailbox_fd >= 0) mailbox_fd = high_fd(mailbox_fd);  // (not one the dup2s above overwrite)
  if (mailbox_fd >= 0 && ftruncate(mailbox_fd, off_t(host::kMailboxBytes)) == 0) {
    void* m = mmap(nullptr, host::kMailboxBytes, PROT_READ | PROT_WRITE, MAP_SHARED, mailbox_fd, 0);
    if (m != MAP_FAILED) {
      mapping_ = m;
      box_ = host::Mailbox::over(m);
      posix_spawn_file_actions_adddup2(&actions, mailbox_fd, 5);
    }
  }
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);  // its own group: whatever it forks dies with it
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  run_dir_ = std::make_unique<RunDirectory>();
  std::vector<std::string> words = {host.string()};
  for (std::string& a : confinement_arguments(*run_dir_, limits)) words.push_back(std::move(a));
  words.insert(words.end(),
               {fs::absolute(library).string(), std::to_string((long long)limits.memory_mb),
                std::to_string((long long)limits.log_mb),
                std::to_string((long long)std::ceil(limits.cpu_s))});
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const std::string& exe = words[0];
  int rc = posix_spawn(&pid_, exe.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(requests[0]);
  close(answers[1]);
  close(log_fd);
  if (mailbox_fd >= 0) close(mailbox_fd);
  to_host_ = requests[1];
  from_host_ = answers[0];
  if (rc != 0) {
    pid_ = -1;
    stop();
    throw ControllerFailure(exe + ": cannot start: " + std::strerror(rc));
  }
  std::string hello(request(
      "", 'H', after(start_timeout_s), [] { return std::string("loading the library"); },
      start_timeout_s));
  try {
    host::Reader r(hello);
    r.u32();
    name_ = r.str();
    parameters_json_ = r.str();
    has_parameters_ = r.u8() != 0;
  } catch (const std::exception&) {
    fail("its hello message is malformed");
  }
}

PluginHost::~PluginHost() {
  stop();
}

void PluginHost::stop() {
  if (to_host_ >= 0) close(to_host_);
  if (from_host_ >= 0) close(from_host_);
  to_host_ = from_host_ = -1;
  end_plugin_process(pid_);
  pid_ = -1;
  if (mapping_) munmap(mapping_, host::kMailboxBytes);
  mapping_ = nullptr;
  box_ = {};
}

std::string PluginHost::exit_description() {
  if (pid_ <= 0) return "it is not running";
  ProcessEnd end = wait_for_end(pid_, 1.0);
  if (!end.ended) return "it closed its answer pipe";
  if (end.signaled) return "the plug-in crashed: killed by signal " + signal_text(end.code);
  return "the plug-in's process exited with status " + std::to_string(end.code);
}

void PluginHost::fail(const std::string& why) {
  stop();
  throw ControllerFailure(library_.string() + ": " + why);
}

void PluginHost::send_on_pipe(const std::string& message, const Describe& what) {
  const char* p = message.data();
  size_t left = message.size();
  while (left > 0) {
    ssize_t n = write(to_host_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(exit_description() + " while " + what());
    p += n;
    left -= size_t(n);
  }
}

std::string PluginHost::receive_on_pipe(Clock::time_point deadline, const Describe& what,
                                        double limit_s) {
  std::string got;
  size_t need = 5;
  char buffer[65536];
  while (got.size() < need) {
    double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (remaining <= 0) time_out(what, limit_s);
    pollfd in{from_host_, POLLIN, 0};
    int ready = poll(&in, 1, int(std::min(remaining * 1000 + 1, 1e9)));
    if (ready < 0 && errno == EINTR) continue;
    if (ready <= 0) continue;
    ssize_t n = read(from_host_, buffer, std::min(sizeof buffer, need - got.size()));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(exit_description() + " while " + what());
    got.append(buffer, size_t(n));
    if (got.size() == 5 && need == 5) need = 5 + message_length(got, what);
  }
  return got;
}

uint32_t PluginHost::message_length(const std::string& framed, const Describe& what) {
  uint32_t length;
  std::memcpy(&length, framed.data() + 1, 4);
  if (length > host::kMaxMessage)
    fail("it wrote something that is not an answer (a message of " + std::to_string(length) +
         " bytes) while " + what());
  return length;
}

void PluginHost::time_out(const Describe& what, double limit_s) {
  std::string text = what();
  fail(text + " took longer than " + format_number(limit_s) + " s" +
       (text.rfind("step", 0) == 0 ? " (the per-step limit)" : ""));
}

std::string_view PluginHost::unframe(const std::string& framed, char expected,
                                     const Describe& what) {
  std::string_view payload = std::string_view(framed).substr(5);
  if (framed[0] == 'E') {
    std::string text;
    try {
      host::Reader r(payload);
      text = r.str();
    } catch (const std::exception&) {
      text = "(a malformed error message)";
    }
    fail(text);
  }
  if (framed[0] != expected)
    fail("it answered '" + std::string(1, framed[0]) + "' while " + what());
  return payload;
}

std::string_view PluginHost::request(const std::string& message, char expected,
                                     Clock::time_point deadline, const Describe& what,
                                     double limit_s) {
  if (to_host_ < 0) fail("its process has ended");
  // An answer nobody asked for (a second one to the last step, or stray bytes) is a violation.
  // With the shared memory, answers do not come on the pipe: it is looked at every 32nd request
  // (a system call each time) and at the end of the run.
  if (!message.empty() && (!box_.header || (posted_ & 31) == 31)) check_pipe_is_quiet();
  if (message.empty() || !box_.header) {  // the hello, or no shared memory: the pipes alone
    send_on_pipe(message, what);
    received_ = receive_on_pipe(deadline, what, limit_s);
    return unframe(received_, expected, what);
  }
  host::MailboxHeader& h = *box_.header;
  if (h.answer.load(std::memory_order_acquire) != answered_)
    fail("it posted an answer without being asked (two answers to one step?)");
  const bool via_pipe = message.size() > host::kMailboxArea;
  if (!via_pipe) std::memcpy(box_.request_area, message.data(), message.size());
  h.request_bytes.store(via_pipe ? host::kViaPipe : uint32_t(message.size()),
                        std::memory_order_relaxed);
  const uint32_t number = ++posted_;
  host::post(h.request, number, h.host_sleeping);
  if (via_pipe) send_on_pipe(message, what);

  // The answer: spin a little (it usually comes within microseconds), then sleep on the futex in
  // slices, looking at the deadline and the pipe (an error message, the host's end) after each.
  if (!host::spin_until_changed(h.answer, answered_,
                                host::spin_budget(std::chrono::microseconds(50)))) {
    for (;;) {
      double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
      if (remaining <= 0) time_out(what, limit_s);
      pollfd in{from_host_, POLLIN, 0};
      if (poll(&in, 1, 0) > 0) {
        // Before an answer is posted the pipe holds only an error or the host's end: a message
        // too large for the area is written to the pipe after its answer is posted.
        std::string framed = receive_on_pipe(deadline, what, limit_s);
        if (framed[0] == 'E') unframe(framed, 'E', what);  // fails with the error's text
        fail("it wrote to its answer pipe without being asked (two answers to one step?) while " +
             what());
      }
      double slice = std::min(remaining, 0.01);
      timespec wait{0, long(slice * 1e9)};
      if (host::sleep_while(h.answer, answered_, h.bench_sleeping, &wait)) break;
    }
  }
  answered_ = h.answer.load(std::memory_order_acquire);
  if (answered_ != number) fail("it answered out of turn (two answers to one step?)");
  // Read once: the host may change it at any time.
  const uint32_t bytes = h.answer_bytes.load(std::memory_order_relaxed);
  std::string& framed = received_;  // (its memory kept from step to step)
  if (bytes == host::kViaPipe) {
    framed = receive_on_pipe(deadline, what, limit_s);
  } else {
    if (bytes < 5 || bytes > host::kMailboxArea)
      fail("it posted something that is not an answer (" + std::to_string(bytes) +
           " bytes) while " + what());
    framed.assign(box_.answer_area, bytes);
    if (message_length(framed, what) != bytes - 5)
      fail("it posted something that is not an answer (its length is not the area's) while " +
           what());
  }
  return unframe(framed, expected, what);
}

void PluginHost::check_pipe_is_quiet() {
  pollfd early{from_host_, POLLIN, 0};
  if (poll(&early, 1, 0) > 0 && (early.revents & POLLIN))
    fail("it wrote to its answer pipe without being asked (two answers to one step?)");
}

void PluginHost::end() {
  if (to_host_ < 0) return;
  if (box_.header) check_pipe_is_quiet();
  host::Writer bye('X');
  const std::string& message = bye.finish();
  if (box_.header) {
    std::memcpy(box_.request_area, message.data(), message.size());
    box_.header->request_bytes.store(uint32_t(message.size()), std::memory_order_relaxed);
    host::post(box_.header->request, ++posted_, box_.header->host_sleeping);
  } else {
    ssize_t ignored = write(to_host_, message.data(), message.size());
    (void)ignored;
  }
  close(to_host_);
  to_host_ = -1;
  // A moment to destroy its state and exit on its own; then stop() kills what is left.
  if (pid_ > 0) wait_for_end(pid_, 0.1);
  stop();
}

PluginLibrary::PluginLibrary(const fs::path& path) : path_(path) {
  if (!fs::exists(path)) throw Error(path.string() + ": no such controller plug-in library");
  try {
    PluginHost probe(path, {}, ProcessLimits{}, kProbeTimeout);
    name_ = probe.name();
    parameters_json_ = probe.parameters_json();
    has_parameters_ = probe.has_parameters();
    probe.end();
  } catch (const ControllerFailure& e) {
    throw Error(e.what());
  }
}

PluginLibrary::~PluginLibrary() {
  if (handle_) dlclose(handle_);
}

const autogdm_controller_api& PluginLibrary::in_process() const {
  std::lock_guard lock(mutex_);
  if (api_) return *api_;
  // Checked by the host already; loaded here only when asked for.
  handle_ = dlopen(fs::absolute(path_).c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle_) throw Error(path_.string() + ": cannot load the plug-in: " + dlerror());
  using Entry = const autogdm_controller_api* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle_, "autogdm_controller"));
  const autogdm_controller_api* api = entry ? entry() : nullptr;
  if (!api || api->abi_version != AUTOGDM_CONTROLLER_ABI_VERSION || !api->create || !api->step ||
      !api->destroy)
    throw Error(path_.string() + ": its controller table changed after it was checked");
  api_ = api;
  return *api_;
}

InProcessLibController::InProcessLibController(std::shared_ptr<const PluginLibrary> library,
                                               std::string params_json)
    : library_(std::move(library)), params_json_(std::move(params_json)) {}

InProcessLibController::~InProcessLibController() {
  release();
}

void InProcessLibController::release() {
  if (state_) library_->in_process().destroy(state_);
  state_ = nullptr;
}

void InProcessLibController::begin(const RunInfo& info) {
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
  state_ = library_->in_process().create(&c, error, sizeof error);
  error[sizeof error - 1] = '\0';
  if (!state_)
    throw ControllerFailure(library_->path().string() +
                            ": create() failed: " + (error[0] ? std::string(error) : "no message"));
  obs_.assign(size_t(info.agents), autogdm_observation{});
  neighbours_.assign(size_t(info.agents), {});
  commands_.assign(size_t(info.agents), autogdm_command{});
}

void InProcessLibController::step(std::span<const Observation> observations,
                                  std::span<Command> commands) {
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
    for (int k = 0; k < 4; ++k) c.laser[k] = o.laser[size_t(k)];
    c.gas = o.gas;
    c.has_wind = o.has_wind;
    c.wind[0] = o.has_wind ? o.wind.x : 0;
    c.wind[1] = o.has_wind ? o.wind.y : 0;
    neighbours_[a].clear();
    for (const Neighbour& n : o.neighbours)
      neighbours_[a].push_back({n.id, n.position.x, n.position.y, n.gas});
    c.neighbour_count = int32_t(neighbours_[a].size());
    c.neighbours = neighbours_[a].data();
    commands_[a] = {0, 0};
  }
  char error[512] = "";
  int rc = library_->in_process().step(state_, obs_.data(), int32_t(obs_.size()), commands_.data(),
                                       error, sizeof error);
  error[sizeof error - 1] = '\0';
  if (rc != 0)
    throw ControllerFailure(library_->path().string() + ": step() at t = " +
                            format_significant(observations.empty() ? 0 : observations[0].t, 6) +
                            " s returned " + std::to_string(rc) + ": " +
                            (error[0] ? std::string(error) : "no message"));
  for (size_t a = 0; a < commands.size(); ++a)
    commands[a].velocity = {commands_[a].vx, commands_[a].vy};
}

std::vector<ParamSpec> PluginLibrary::parameters() const {
  if (!has_parameters_) return {};
  Json j;
  try {
    j = Json::parse(parameters_json_);
  } catch (const Json::exception& e) {
    throw Error(path_.string() + ": parameters_json is not valid JSON: " + e.what());
  }
  return param_specs_from_json(j, path_.string() + " parameters_json");
}

LibController::LibController(std::shared_ptr<const PluginLibrary> library, std::string params_json,
                             fs::path log, double step_timeout, double run_timeout,
                             double start_timeout, ProcessLimits limits)
    : library_(std::move(library)),
      params_json_(std::move(params_json)),
      log_(std::move(log)),
      step_timeout_(step_timeout),
      run_timeout_(run_timeout),
      start_timeout_(start_timeout),
      limits_(limits) {}

LibController::~LibController() = default;

void LibController::begin(const RunInfo& info) {
  host_.reset();
  run_deadline_ = after(run_timeout_);
  host_ = std::make_unique<PluginHost>(library_->path(), log_, limits_, start_timeout_);
  sequence_ = 0;
  host::Writer w('B');
  w.i32(info.agents).f64(info.dt).f64(info.speed).f64(info.run_length).f64(info.laser_range);
  w.u64(info.seed).i32(info.has_wind).str(params_json_);
  host_->request(
      w.finish(), 'O', std::min(run_deadline_, after(step_timeout_)),
      [] { return std::string("create()"); }, step_timeout_);
}

void LibController::step(std::span<const Observation> observations, std::span<Command> commands) {
  if (!host_) throw ControllerFailure(library_->path().string() + ": step before begin");
  host::Writer& w = step_message_.restart('S');
  // Numbered, so that an answer to another step (a plug-in writing to the answer pipe itself)
  // cannot pass for this one.
  const uint32_t sequence = ++sequence_;
  w.u32(sequence).i32(int32_t(observations.size()));
  for (const Observation& o : observations) {
    w.i32(o.agent).i32(o.crashed).f64(o.t).f64(o.position.x).f64(o.position.y);
    w.f64(o.velocity.x).f64(o.velocity.y);
    for (double l : o.laser) w.f64(l);
    w.f64(o.gas).i32(o.has_wind).f64(o.has_wind ? o.wind.x : 0).f64(o.has_wind ? o.wind.y : 0);
    w.i32(int32_t(o.neighbours.size()));
    for (const Neighbour& n : o.neighbours)
      w.i32(n.id).f64(n.position.x).f64(n.position.y).f64(n.gas);
  }
  double t = observations.empty() ? 0 : observations[0].t;
  bool run_limit = run_deadline_ < after(step_timeout_);
  std::string_view answer = host_->request(
      w.finish(), 'C', std::min(run_deadline_, after(step_timeout_)),
      [t, run_limit] {
        return run_limit ? std::string("the run") : "step() at t = " + format_number(t) + " s";
      },
      run_limit ? run_timeout_ : step_timeout_);
  bool in_turn = true;
  try {
    host::Reader r(answer);
    in_turn = r.u32() == sequence;
    if (!in_turn) throw std::runtime_error("sequence");
    if (r.i32() != int32_t(commands.size())) throw std::runtime_error("count");
    for (Command& c : commands) {
      c.velocity.x = r.f64();
      c.velocity.y = r.f64();
    }
    if (!r.done()) throw std::runtime_error("extra");
  } catch (const std::exception&) {
    host_.reset();
    throw ControllerFailure(library_->path().string() +
                            (in_turn ? ": its answer is not one command per agent"
                                     : ": it answered out of turn (two answers to one step?)"));
  }
}

void LibController::end() {
  if (host_) host_->end();
  host_.reset();
}

}  // namespace autogdm
