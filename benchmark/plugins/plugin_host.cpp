// autogdm-plugin-host LIB.so MEMORY_MB LOG_MB: the process a lib: plug-in runs in. autogdm bench
// starts one per run (and one to check the library when the spec is parsed); the library is
// loaded here, never in bench, so nothing it does (code run at load, crashes, hangs, stray writes,
// forks) can touch bench or the scores: bench simulates, this process only turns observations into
// commands (host_protocol.hpp). fd 3 carries requests, fd 4 answers; stdout and stderr go to the
// run's log.
#include <dlfcn.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "autogdm/controller_abi.h"
#include "host_protocol.hpp"

using namespace autogdm::host;

namespace {

constexpr int kRequests = 3, kAnswers = 4;

bool write_all(const std::string& s) {
  const char* p = s.data();
  size_t left = s.size();
  while (left > 0) {
    ssize_t n = write(kAnswers, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    left -= size_t(n);
  }
  return true;
}

bool read_exact(char* p, size_t n) {
  while (n > 0) {
    ssize_t got = read(kRequests, p, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) return false;
    p += got;
    n -= size_t(got);
  }
  return true;
}

[[noreturn]] void fail(const std::string& message) {
  write_all(Writer('E').str(message).finish());
  _exit(0);
}

void limit(int resource, unsigned long long bytes) {
  rlimit r{bytes, bytes};
  setrlimit(resource, &r);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    const char usage[] =
        "usage: autogdm-plugin-host LIB.so MEMORY_MB LOG_MB (run by autogdm bench)\n";
    ssize_t ignored = write(2, usage, sizeof usage - 1);
    (void)ignored;
    return 2;
  }
  prctl(PR_SET_PDEATHSIG, SIGKILL);  // never outlive bench
  if (getppid() == 1) return 1;
  signal(SIGPIPE, SIG_IGN);
  signal(SIGXFSZ, SIG_IGN);  // a log at its size limit stops growing; the run goes on
  unsigned long long memory_mb = std::strtoull(argv[2], nullptr, 10);
  unsigned long long log_mb = std::strtoull(argv[3], nullptr, 10);
  // Allocated memory, not address space: runtimes that reserve large ranges they never touch
  // (JVMs, V8) still start.
  if (memory_mb > 0) limit(RLIMIT_DATA, memory_mb << 20);
  if (log_mb > 0) limit(RLIMIT_FSIZE, log_mb << 20);

  void* handle = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
  if (!handle) fail(std::string("cannot load the plug-in: ") + dlerror());
  using Entry = const autogdm_controller_api* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "autogdm_controller"));
  if (!entry)
    fail("exports no autogdm_controller() (see benchmark/include/autogdm/controller_abi.h)");
  const autogdm_controller_api* api = entry();
  if (!api) fail("autogdm_controller() returned NULL");
  if (api->abi_version != AUTOGDM_CONTROLLER_ABI_VERSION)
    fail("built for controller ABI version " + std::to_string(api->abi_version) +
         ", this autogdm speaks version " + std::to_string(AUTOGDM_CONTROLLER_ABI_VERSION));
  if (!api->create || !api->step || !api->destroy) fail("its table lacks create, step or destroy");
  if (!write_all(Writer('H')
                     .u32(api->abi_version)
                     .str(api->name ? api->name : "")
                     .str(api->parameters_json ? api->parameters_json : "")
                     .u8(api->parameters_json != nullptr)
                     .finish()))
    return 1;

  void* state = nullptr;
  std::string params;
  std::vector<autogdm_observation> obs;
  std::vector<std::vector<autogdm_neighbour>> neighbours;
  std::vector<autogdm_command> commands;
  for (;;) {
    char header[5];
    if (!read_exact(header, 5)) break;  // bench closed the pipe
    uint32_t length;
    std::memcpy(&length, header + 1, 4);
    if (length > kMaxMessage) return 3;
    std::string payload(length, '\0');
    if (!read_exact(payload.data(), length)) break;
    Reader r(payload);
    char error[512] = "";
    try {
      if (header[0] == 'B') {
        if (state) api->destroy(state);
        state = nullptr;
        autogdm_run_info info{};
        info.agents = r.i32();
        info.dt = r.f64();
        info.speed = r.f64();
        info.run_length = r.f64();
        info.laser_range = r.f64();
        info.seed = r.u64();
        info.has_wind = r.i32();
        params = r.str();
        info.params_json = params.c_str();
        obs.assign(size_t(std::max(0, info.agents)), autogdm_observation{});
        neighbours.assign(obs.size(), {});
        commands.assign(obs.size(), autogdm_command{});
        state = api->create(&info, error, sizeof error);
        error[sizeof error - 1] = '\0';  // a plug-in that forgot the NUL
        if (!state) fail(std::string("create() failed: ") + (error[0] ? error : "no message"));
        if (!write_all(Writer('O').finish())) break;
      } else if (header[0] == 'S') {
        uint32_t sequence = r.u32();
        int32_t n = r.i32();
        if (!state || n != int32_t(obs.size())) return 3;
        double t = 0;
        for (int32_t a = 0; a < n; ++a) {
          autogdm_observation& o = obs[size_t(a)];
          o.agent = r.i32();
          o.crashed = r.i32();
          o.t = r.f64();
          if (a == 0) t = o.t;
          o.x = r.f64();
          o.y = r.f64();
          o.vx = r.f64();
          o.vy = r.f64();
          for (double& l : o.laser) l = r.f64();
          o.gas = r.f64();
          o.has_wind = r.i32();
          o.wind[0] = r.f64();
          o.wind[1] = r.f64();
          int32_t m = r.i32();
          auto& list = neighbours[size_t(a)];
          list.resize(size_t(std::max(0, m)));
          for (autogdm_neighbour& x : list) {
            x.id = r.i32();
            x.x = r.f64();
            x.y = r.f64();
            x.gas = r.f64();
          }
          o.neighbour_count = int32_t(list.size());
          o.neighbours = list.data();
          commands[size_t(a)] = {0, 0};
        }
        int rc = api->step(state, obs.data(), n, commands.data(), error, sizeof error);
        error[sizeof error - 1] = '\0';
        if (rc != 0) {
          char t_text[32];
          snprintf(t_text, sizeof t_text, "%g", t);
          fail(std::string("step() at t = ") + t_text + " s returned " + std::to_string(rc) + ": " +
               (error[0] ? error : "no message"));
        }
        Writer w('C');
        w.u32(sequence).i32(n);
        for (const autogdm_command& c : commands) w.f64(c.vx).f64(c.vy);
        if (!write_all(w.finish())) break;
      } else if (header[0] == 'X') {
        break;
      } else {
        return 3;
      }
    } catch (const std::exception&) {
      return 3;  // a malformed request: bench never sends one
    }
  }
  if (state) api->destroy(state);
  return 0;
}
