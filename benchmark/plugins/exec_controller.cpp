#include "exec_controller.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>

#include "autogdm/formats/number_format.hpp"
#include "lib_controller.hpp"

extern char** environ;

namespace autogdm {
namespace fs = std::filesystem;
namespace {

constexpr int kProtocolVersion = 1;

std::string tail_of(const fs::path& path, size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  in.seekg(0, std::ios::end);
  auto size = size_t(in.tellg());
  size_t from = size > bytes ? size - bytes : 0;
  in.seekg(std::streamoff(from));
  std::string text(size - from, '\0');
  in.read(text.data(), std::streamsize(text.size()));
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

}  // namespace

// The words of a command line (split at spaces and quotes, and at '=' in options) that name an
// existing file or folder, as absolute paths.
std::vector<std::string> command_paths(const std::string& command) {
  std::vector<std::string> out;
  std::string word;
  auto take = [&] {
    if (!word.empty()) {
      std::string candidate = word;
      if (size_t eq = candidate.find('='); eq != std::string::npos && candidate[0] == '-')
        candidate = candidate.substr(eq + 1);
      std::error_code ec;
      if (!candidate.empty() && fs::exists(candidate, ec))
        out.push_back(fs::absolute(candidate, ec).lexically_normal().string());
    }
    word.clear();
  };
  for (char c : command) {
    if (c == ' ' || c == '\t' || c == '\'' || c == '"' || c == ';' || c == '|' || c == '&')
      take();
    else
      word += c;
  }
  take();
  return out;
}

// autogdm-plugin-host's command line for `command` as an exec: program: the host, its
// confinement options (the run directory, what the command names, --plugin-read), the limits.
std::vector<std::string> exec_host_command(const RunDirectory& run_dir, const ProcessLimits& limits,
                                           const std::string& command) {
  std::vector<std::string> words = {plugin_host_path().string()};
  for (std::string& a : confinement_arguments(run_dir, limits, command_paths(command)))
    words.push_back(std::move(a));
  words.insert(words.end(), {"--exec", std::to_string((long long)limits.memory_mb),
                             std::to_string((long long)limits.log_mb),
                             std::to_string((long long)std::ceil(limits.cpu_s)), command});
  return words;
}

std::string run_confined(const std::string& command, const ProcessLimits& limits,
                         double timeout_s) {
  ignore_plugin_signals();
  int out_pipe[2];
  if (pipe2(out_pipe, O_CLOEXEC) != 0)
    throw Error(std::string("cannot create a pipe: ") + std::strerror(errno));
  FILE* err = tmpfile();
  if (!err) throw Error(std::string("cannot make a temporary file: ") + std::strerror(errno));
  RunDirectory run_dir;
  ProcessLimits bounded = limits;
  bounded.cpu_s = timeout_s + 10;
  std::vector<std::string> words = exec_host_command(run_dir, bounded, command);
  const std::string& host = words[0];
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fileno(err), 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  pid_t pid = -1;
  int rc = posix_spawn(&pid, host.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(out_pipe[1]);
  std::string output;
  bool timed_out = false;
  if (rc == 0) {
    auto deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(timeout_s));
    char chunk[65536];
    for (;;) {
      auto now = std::chrono::steady_clock::now();
      if (now >= deadline) {
        timed_out = true;
        break;
      }
      int ms = int(std::ceil(std::chrono::duration<double, std::milli>(deadline - now).count()));
      pollfd p{out_pipe[0], POLLIN, 0};
      int ready = poll(&p, 1, ms);
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) continue;
      ssize_t n = read(out_pipe[0], chunk, sizeof chunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      output.append(chunk, size_t(n));
      if (output.size() > (size_t(1) << 20)) break;
    }
  }
  close(out_pipe[0]);
  ProcessEnd end = rc == 0 ? wait_for_end(pid, timed_out ? 0 : 2.0) : ProcessEnd{};
  if (rc == 0) end_plugin_process(pid);
  std::string tail;
  if (fseek(err, 0, SEEK_END) == 0) {
    long size = ftell(err);
    long from = std::max(0L, size - 600);
    tail.resize(size_t(size - from));
    fseek(err, from, SEEK_SET);
    tail.resize(fread(tail.data(), 1, tail.size(), err));
  }
  fclose(err);
  while (!tail.empty() && (tail.back() == '\n' || tail.back() == ' ')) tail.pop_back();
  if (rc != 0) throw Error("cannot start " + host + ": " + std::strerror(rc));
  if (timed_out) throw Error("it did not finish within " + format_number(timeout_s) + " s");
  if (!end.ended || end.signaled || end.code != 0)
    throw Error(std::string(end.signaled ? "it was killed by signal " + signal_text(end.code)
                                         : "it exited with status " + std::to_string(end.code)) +
                (tail.empty() ? "" : ": " + tail));
  return output;
}

namespace {

void append_number(std::string& s, double v) {
  if (!std::isfinite(v)) v = 0;
  s += format_number(v);
}

}  // namespace

ExecController::ExecController(std::string command, Json params, fs::path log, ExecLimits limits)
    : command_(std::move(command)),
      params_(std::move(params)),
      log_(std::move(log)),
      limits_(limits) {}

ExecController::~ExecController() {
  stop();
}

std::string ExecController::exit_description() {
  if (pid_ <= 0) return "it is not running";
  // It closed its stdout; give it a moment to finish dying.
  ProcessEnd end = wait_for_end(pid_, 0.5);
  if (!end.ended) return "it closed its output";
  if (end.signaled) return "it was killed by signal " + signal_text(end.code);
  return "it exited with status " + std::to_string(end.code);
}

void ExecController::fail(const std::string& why) {
  stop();
  std::string tail = tail_of(log_, 400);
  std::string message = "exec:" + command_ + ": " + why;
  if (!tail.empty()) message += "; its stderr ends: " + tail;
  message += " (log: " + log_.string() + ")";
  throw ControllerFailure(message);
}

void ExecController::stop() {
  if (to_child_ >= 0) close(to_child_);
  if (from_child_ >= 0) close(from_child_);
  to_child_ = from_child_ = -1;
  end_plugin_process(pid_);
  pid_ = -1;
}

void ExecController::begin(const RunInfo& info) {
  stop();
  buffer_.clear();
  agents_ = info.agents;
  int in_pipe[2], out_pipe[2];
  if (pipe2(in_pipe, O_CLOEXEC) != 0 || pipe2(out_pipe, O_CLOEXEC) != 0)
    throw Error(std::string("cannot create pipes: ") + std::strerror(errno));
  fs::create_directories(log_.parent_path());
  int log_fd = open(log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log_fd < 0) throw Error(log_.string() + ": cannot write: " + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, in_pipe[0], 0);
  posix_spawn_file_actions_adddup2(&actions, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, log_fd, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t defaults;
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGPIPE);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF);
  ignore_plugin_signals();
  // Through autogdm-plugin-host --exec: it sets the limits (-d as RLIMIT_DATA, the log as
  // RLIMIT_FSIZE; SIGXFSZ is ignored in bench and so in the child: a log at its limit stops
  // growing), runs /bin/sh -c COMMAND and, as a reaper, ends every process the command leaves.
  // Confined as a lib: plug-in is (confinement.hpp), with processes and programs allowed; it
  // may read the files and folders its command names (and --plugin-read's).
  run_dir_ = std::make_unique<RunDirectory>();
  std::vector<std::string> words = exec_host_command(*run_dir_, limits_.process, command_);
  const std::string host = words[0];
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  int rc = posix_spawn(&pid_, host.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  close(in_pipe[0]);
  close(out_pipe[1]);
  close(log_fd);
  to_child_ = in_pipe[1];
  from_child_ = out_pipe[0];
  if (rc != 0) {
    pid_ = -1;
    fail("cannot start " + host + ": " + std::strerror(rc));
  }
  run_deadline_ = std::chrono::steady_clock::now() +
                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>(limits_.run_s));
  Json starts = Json::array();
  for (const ArenaPose& p : info.starts) starts.push_back({p.position.x, p.position.y, p.yaw});
  Json hello = {{"type", "begin"},
                {"protocol", kProtocolVersion},
                {"agents", info.agents},
                {"dt", info.dt},
                {"speed", info.speed},
                {"run_length", info.run_length},
                {"laser_range", info.laser_range},
                {"seed", info.seed},
                {"has_wind", info.has_wind},
                {"arena_half_size", {info.arena_half_size.x, info.arena_half_size.y}},
                {"starts", starts},
                {"params", params_}};
  send(hello.dump() + "\n", 0);
  auto deadline = std::chrono::steady_clock::now() +
                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                      std::chrono::duration<double>(limits_.start_s));
  std::string line = receive(deadline, 0, "answer to the begin message", limits_.start_s);
  Json answer;
  try {
    answer = Json::parse(line);
  } catch (const Json::exception&) {
    fail("its answer to the begin message is not JSON: '" + line.substr(0, 80) + "'");
  }
  if (!answer.is_object() || answer.value("type", std::string()) != "ready")
    fail("it answered the begin message with " + line.substr(0, 80) +
         ", not {\"type\": \"ready\"}");
}

void ExecController::send(const std::string& line, double t) {
  const char* p = line.data();
  size_t left = line.size();
  while (left > 0) {
    ssize_t n = write(to_child_, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      fail("it stopped reading its input at t = " + format_number(t) + " s: " + exit_description());
    p += n;
    left -= size_t(n);
  }
}

std::string ExecController::receive(std::chrono::steady_clock::time_point deadline, double t,
                                    const std::string& waiting_for, double limit_s) {
  char chunk[65536];
  for (;;) {
    size_t newline = buffer_.find('\n');
    if (newline != std::string::npos) {
      std::string line = buffer_.substr(0, newline);
      buffer_.erase(0, newline + 1);
      return line;
    }
    auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      bool run_limit = deadline >= run_deadline_;
      fail(run_limit ? "the run outlived its limit of " + format_number(limits_.run_s) + " s"
                     : "no " + waiting_for + " within " + format_number(limit_s) +
                           " s at t = " + format_number(t) + " s (it hangs)");
    }
    int ms = int(std::ceil(std::chrono::duration<double, std::milli>(deadline - now).count()));
    pollfd p{from_child_, POLLIN, 0};
    int ready = poll(&p, 1, ms);
    if (ready < 0 && errno == EINTR) continue;
    if (ready == 0) continue;
    ssize_t n = read(from_child_, chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      fail("it ended before " + waiting_for + " at t = " + format_number(t) +
           " s: " + exit_description());
    buffer_.append(chunk, size_t(n));
    if (buffer_.size() > (size_t(16) << 20)) fail("it wrote more than 16 MB without a newline");
  }
}

void ExecController::check_quiet(double t) {
  // One answer per message (docs/controller-protocol.md): anything already waiting is an answer
  // nobody asked for.
  for (;;) {
    pollfd p{from_child_, POLLIN, 0};
    if (poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) break;
    char chunk[4096];
    ssize_t n = read(from_child_, chunk, sizeof chunk);
    if (n <= 0) break;
    buffer_.append(chunk, size_t(n));
    if (buffer_.size() > 65536) break;
  }
  if (buffer_.find_first_not_of(" \t\r\n") != std::string::npos)
    fail("it wrote a line nobody asked for before t = " + format_number(t) +
         " s (two answers to one message?): '" + buffer_.substr(0, 80) + "'");
  buffer_.clear();
}

void ExecController::step(std::span<const Observation> obs, std::span<Command> commands) {
  double t = obs.empty() ? 0 : obs[0].t;
  check_quiet(t);
  // Written by hand: this message goes out every step, nlohmann would build a tree for it.
  std::string& m = message_;
  m.clear();
  m += "{\"type\":\"step\",\"t\":";
  append_number(m, t);
  m += ",\"agents\":[";
  for (size_t a = 0; a < obs.size(); ++a) {
    const Observation& o = obs[a];
    if (a) m += ',';
    m += "{\"id\":" + std::to_string(o.agent) + ",\"crashed\":" + (o.crashed ? "true" : "false");
    m += ",\"x\":";
    append_number(m, o.position.x);
    m += ",\"y\":";
    append_number(m, o.position.y);
    m += ",\"vx\":";
    append_number(m, o.velocity.x);
    m += ",\"vy\":";
    append_number(m, o.velocity.y);
    m += ",\"laser\":[";
    for (int k = 0; k < 4; ++k) {
      if (k) m += ',';
      append_number(m, o.laser[k]);
    }
    m += "],\"gas\":";
    append_number(m, o.gas);
    if (o.has_wind) {
      m += ",\"wind\":[";
      append_number(m, o.wind.x);
      m += ',';
      append_number(m, o.wind.y);
      m += ']';
    } else {
      m += ",\"wind\":null";
    }
    m += ",\"neighbours\":[";
    for (size_t k = 0; k < o.neighbours.size(); ++k) {
      const Neighbour& n = o.neighbours[k];
      if (k) m += ',';
      m += "{\"id\":" + std::to_string(n.id) + ",\"x\":";
      append_number(m, n.position.x);
      m += ",\"y\":";
      append_number(m, n.position.y);
      m += ",\"gas\":";
      append_number(m, n.gas);
      m += '}';
    }
    m += "]}";
  }
  m += "]}\n";
  send(m, t);
  auto deadline =
      std::min(run_deadline_, std::chrono::steady_clock::now() +
                                  std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                      std::chrono::duration<double>(limits_.step_s)));
  std::string line = receive(deadline, t, "answer", limits_.step_s);
  std::string at = " at t = " + format_number(t) + " s";
  Json answer;
  try {
    answer = Json::parse(line);
  } catch (const Json::exception&) {
    fail("its answer" + at + " is not JSON: '" + line.substr(0, 80) + "'");
  }
  if (!answer.is_object() || !answer.contains("commands") || !answer["commands"].is_array() ||
      answer["commands"].size() != obs.size()) {
    fail("its answer" + at + " is not {\"commands\": [[vx, vy] x " + std::to_string(obs.size()) +
         "]}: '" + line.substr(0, 80) + "'");
  }
  for (size_t a = 0; a < obs.size(); ++a) {
    const Json& c = answer["commands"][a];
    if (!c.is_array() || c.size() != 2 || !c[0].is_number() || !c[1].is_number())
      fail("command " + std::to_string(a) + at + " is not [vx, vy]: " + c.dump().substr(0, 80));
    commands[a].velocity = {c[0].get<double>(), c[1].get<double>()};
  }
}

void ExecController::end() {
  if (to_child_ >= 0) {
    std::string bye = "{\"type\":\"end\"}\n";
    ssize_t ignored = write(to_child_, bye.data(), bye.size());
    (void)ignored;
    close(to_child_);
    to_child_ = -1;
  }
  // A well-behaved controller exits on end of input; give it a moment, then stop it.
  if (pid_ > 0) wait_for_end(pid_, 1.0);
  stop();
}

}  // namespace autogdm
