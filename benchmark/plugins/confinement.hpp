#pragma once

// What autogdm-plugin-host does to confine a plug-in (docs/plugins.md, "Confinement"), in the
// order it does it:
//  1. enter_namespaces: a user namespace when not root (so the rest needs no privilege), then new
//     PID, mount, IPC, UTS and network namespaces. The host forks the reaper as the PID
//     namespace's init: when it ends, the kernel kills everything left inside, so nothing a
//     plug-in starts outlives the run whatever it does (setsid, double forks, a cleared
//     PR_SET_PDEATHSIG); bench, the host and every other process are outside, with no pid there.
//  2. private_mounts (in the reaper): a private mount tree, a /proc of the new PID namespace only,
//     and a size-limited tmpfs over the run directory, which is the only place the plug-in can
//     write (its size bounds files and shared file mappings alike).
//  3. In the worker: drop_privileges (as root: setgroups, gid and uid nobody, no capabilities;
//     otherwise every capability of the user namespace dropped), restrict_files (Landlock: read
//     and execute only the system's folders, the plug-in's own files and the folders given with
//     --plugin-read; write only in the run directory; no signals or abstract sockets outside the
//     run where the kernel scopes them), then the seccomp policy (seccomp_policy.hpp).
// Each step that the kernel does not offer is skipped and said in the plug-in's log and in
// bench's report (confinement_report), never silently.
#include <fcntl.h>
#include <grp.h>
#include <linux/capability.h>
#include <linux/landlock.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace autogdm::host {

// The user nobody runs as when bench runs as root.
inline constexpr uid_t kNobody = 65534;

inline bool write_text_file(const char* path, const std::string& text) {
  int fd = open(path, O_WRONLY | O_CLOEXEC);
  if (fd < 0) return false;
  bool ok = write(fd, text.data(), text.size()) == ssize_t(text.size());
  close(fd);
  return ok;
}

struct Namespaces {
  bool user = false, pid = false, mount = false, net = false;
};

// Step 1. Afterwards the caller forks: its child is pid 1 of the new PID namespace.
inline Namespaces enter_namespaces(std::string& notes) {
  Namespaces ns;
  const uid_t uid = geteuid();
  const gid_t gid = getegid();
  if (uid != 0) {
    if (unshare(CLONE_NEWUSER) == 0) {
      ns.user = true;
      write_text_file("/proc/self/setgroups", "deny");
      if (!write_text_file("/proc/self/uid_map",
                           std::to_string(uid) + " " + std::to_string(uid) + " 1") ||
          !write_text_file("/proc/self/gid_map",
                           std::to_string(gid) + " " + std::to_string(gid) + " 1"))
        notes += "user namespace without an id map; ";
    } else {
      notes += std::string("no user namespace (") + strerror(errno) + "); ";
    }
  }
  if (unshare(CLONE_NEWPID) == 0)
    ns.pid = true;
  else
    notes += std::string("no PID namespace (") + strerror(errno) + "); ";
  if (unshare(CLONE_NEWNS) == 0)
    ns.mount = true;
  else
    notes += std::string("no mount namespace (") + strerror(errno) + "); ";
  if (unshare(CLONE_NEWNET) == 0)
    ns.net = true;
  else
    notes += std::string("no network namespace (") + strerror(errno) + "); ";
  unshare(CLONE_NEWIPC);  // SysV shared memory is refused by the policy anyway
  unshare(CLONE_NEWUTS);
  return ns;
}

// Step 2, in the new PID namespace's init. `run_dir` exists (bench made it, empty). Returns
// whether the tmpfs is there.
inline bool private_mounts(const Namespaces& ns, const std::string& run_dir, unsigned long long mb,
                           std::string& notes) {
  if (!ns.mount) return false;
  if (mount(nullptr, "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) {
    notes += std::string("mounts not private (") + strerror(errno) + "); ";
    return false;
  }
  if (ns.pid && mount("proc", "/proc", "proc", MS_NOSUID | MS_NODEV | MS_NOEXEC, nullptr) != 0)
    notes += std::string("no /proc of its own (") + strerror(errno) + "); ";
  if (run_dir.empty()) return false;
  std::string options = "size=" + std::to_string(mb) + "m,mode=0700";
  if (geteuid() == 0)
    options += ",uid=" + std::to_string(kNobody) + ",gid=" + std::to_string(kNobody);
  if (mount("autogdm-run", run_dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, options.c_str()) != 0) {
    notes += std::string("run directory on disk, not a tmpfs (") + strerror(errno) + "); ";
    return false;
  }
  return true;
}

// Step 3a. Returns an empty string or what failed (the worker then does not run the plug-in).
inline std::string drop_privileges() {
  for (int cap = 0; cap <= 63; ++cap) prctl(PR_CAPBSET_DROP, cap, 0, 0, 0);
  if (geteuid() == 0) {
    if (setgroups(0, nullptr) != 0 || setresgid(kNobody, kNobody, kNobody) != 0 ||
        setresuid(kNobody, kNobody, kNobody) != 0)
      return std::string("cannot become nobody: ") + strerror(errno);
    if (setresuid(0, 0, 0) == 0) return "could become root again";
  }
  __user_cap_header_struct header{_LINUX_CAPABILITY_VERSION_3, 0};
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capset, &header, data) != 0)
    return std::string("cannot drop capabilities: ") + strerror(errno);
  return {};
}

// Landlock's rights (linux/landlock.h of newer kernels than the headers here may lack some).
inline constexpr uint64_t kLlExecute = 1ULL << 0, kLlWriteFile = 1ULL << 1, kLlReadFile = 1ULL << 2,
                          kLlReadDir = 1ULL << 3, kLlTruncate = 1ULL << 14,
                          kLlIoctlDev = 1ULL << 15;
inline constexpr uint64_t kLlRead = kLlReadFile | kLlReadDir;
inline constexpr uint64_t kLlFileRights =
    kLlExecute | kLlWriteFile | kLlReadFile | kLlTruncate | kLlIoctlDev;
inline constexpr uint64_t kLlScopeAbstractUnix = 1ULL << 0, kLlScopeSignal = 1ULL << 1;

inline int landlock_abi() {
  long v = syscall(SYS_landlock_create_ruleset, nullptr, 0, LANDLOCK_CREATE_RULESET_VERSION);
  return v < 0 ? 0 : int(v);
}

// Every filesystem right an ABI version knows.
inline uint64_t landlock_handled(int abi) {
  uint64_t all = (1ULL << 13) - 1;  // version 1
  if (abi >= 2) all |= 1ULL << 13;  // refer
  if (abi >= 3) all |= kLlTruncate;
  if (abi >= 5) all |= kLlIoctlDev;
  return all;
}

struct PathRule {
  std::string path;
  uint64_t rights;
};

// Step 3b. Returns the ABI version used (0: none, said in `notes`).
inline int restrict_files(const std::vector<PathRule>& rules, std::string& notes) {
  const int abi = landlock_abi();
  if (abi < 1) {
    notes += "no Landlock (files not confined); ";
    return 0;
  }
  struct {
    uint64_t fs, net, scoped;
  } attr{landlock_handled(abi), abi >= 4 ? 3ULL : 0ULL,
         abi >= 6 ? kLlScopeAbstractUnix | kLlScopeSignal : 0ULL};
  size_t size = abi >= 6 ? 24 : abi >= 4 ? 16 : 8;
  int ruleset = int(syscall(SYS_landlock_create_ruleset, &attr, size, 0));
  if (ruleset < 0) {
    notes += std::string("no Landlock ruleset (") + strerror(errno) + "); ";
    return 0;
  }
  for (const PathRule& rule : rules) {
    int fd = open(rule.path.c_str(), O_PATH | O_CLOEXEC);
    if (fd < 0) continue;  // (/lib32 and the like, where the system has none)
    struct stat st {};
    fstat(fd, &st);
    uint64_t rights = rule.rights & attr.fs;
    if (!S_ISDIR(st.st_mode)) rights &= kLlFileRights;
    landlock_path_beneath_attr beneath{rights, fd};
    if (rights && syscall(SYS_landlock_add_rule, ruleset, LANDLOCK_RULE_PATH_BENEATH, &beneath, 0))
      notes += "cannot allow " + rule.path + " (" + strerror(errno) + "); ";
    close(fd);
  }
  prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0);
  long rc = syscall(SYS_landlock_restrict_self, ruleset, 0);
  int error = errno;
  close(ruleset);
  if (rc != 0) {
    notes += std::string("Landlock not applied (") + strerror(error) + "); ";
    return 0;
  }
  return abi;
}

// The rules every plug-in gets: the system's programs, libraries and configuration to read (and
// run), its own /proc entries, the harmless devices, and the run directory to write.
inline std::vector<PathRule> base_rules(const std::string& run_dir) {
  const uint64_t rx = kLlRead | kLlExecute;
  std::vector<PathRule> rules = {{"/usr", rx},
                                 {"/lib", rx},
                                 {"/lib64", rx},
                                 {"/lib32", rx},
                                 {"/libx32", rx},
                                 {"/bin", rx},
                                 {"/sbin", rx},
                                 {"/etc", kLlRead},
                                 {"/proc/self", kLlRead},
                                 {"/sys/devices/system/cpu", kLlRead},
                                 {"/dev/null", kLlRead | kLlWriteFile | kLlTruncate},
                                 {"/dev/zero", kLlRead},
                                 {"/dev/urandom", kLlRead},
                                 {"/dev/random", kLlRead}};
  if (!run_dir.empty()) rules.push_back({run_dir, ~0ULL});
  return rules;
}

}  // namespace autogdm::host
