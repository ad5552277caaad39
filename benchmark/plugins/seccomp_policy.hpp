#pragma once

// The system-call policy of a lib: plug-in's process (autogdm-plugin-host's worker), installed
// before the library is loaded, so code that runs at load time is under it too. A seccomp filter
// (Linux's classic-BPF system-call filter, seccomp(2)) that refuses with EPERM:
//  - new processes: fork, vfork, clone without CLONE_THREAD (threads stay allowed), and clone3
//    (refused with ENOSYS, so that glibc's pthread_create falls back to clone, which is checked);
//  - running another program: execve, execveat;
//  - signals to other processes: kill and tgkill unless aimed at this process itself (raise(),
//    abort() keep working), tkill, pidfd_open, pidfd_send_signal, and reading or writing others'
//    memory: ptrace, process_vm_readv, process_vm_writev;
//  - raising its own limits: setrlimit, and prlimit64 with a new limit (reading one is allowed).
// System calls of another ABI than this build's (x32, or 32-bit calls on a 64-bit kernel) are
// refused as a whole, so the filter cannot be side-stepped by calling through them.
// PR_SET_NO_NEW_PRIVS is set first (required for an unprivileged filter; it also stops set-uid
// programs from gaining rights, moot once exec is refused).
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace autogdm::host {

#if defined(__x86_64__)
inline constexpr uint32_t kAuditArch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
inline constexpr uint32_t kAuditArch = AUDIT_ARCH_AARCH64;
#else
inline constexpr uint32_t kAuditArch = 0;  // no filter on other architectures (said in the docs)
#endif

// Installs the policy for the calling process (and every thread it starts later). Returns 0, or
// the errno of the failing prctl; on an architecture without a filter here, ENOSYS.
inline int forbid_new_processes() {
  if (kAuditArch == 0) return ENOSYS;
  const uint32_t self = uint32_t(getpid());
  using Code = std::vector<sock_filter>;
  Code code;
  auto stmt = [&](uint16_t c, uint32_t k) { code.push_back(BPF_STMT(c, k)); };
  auto jump = [&](uint16_t c, uint32_t k, uint8_t yes, uint8_t no) {
    code.push_back(BPF_JUMP(c, k, yes, no));
  };
  const uint32_t kDeny = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
  const uint32_t kNoSys = SECCOMP_RET_ERRNO | (ENOSYS & SECCOMP_RET_DATA);
  const uint32_t kArg0 = offsetof(seccomp_data, args[0]);  // low 32 bits (little-endian)
  const uint32_t kArg2 = offsetof(seccomp_data, args[2]);
  const uint32_t kArg2High = kArg2 + 4;

  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch));
  jump(BPF_JMP | BPF_JEQ | BPF_K, kAuditArch, 1, 0);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr));
#ifdef __X32_SYSCALL_BIT
  jump(BPF_JMP | BPF_JGE | BPF_K, __X32_SYSCALL_BIT, 0, 1);
  stmt(BPF_RET | BPF_K, kDeny);
#endif
  // Each rule below: "if nr == N, then ... (return)"; a rule not taken leaves nr loaded.
  auto deny = [&](long nr) {
    jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 1);
    stmt(BPF_RET | BPF_K, kDeny);
  };
#ifdef __NR_fork
  deny(__NR_fork);
#endif
#ifdef __NR_vfork
  deny(__NR_vfork);
#endif
  deny(__NR_execve);
#ifdef __NR_execveat
  deny(__NR_execveat);
#endif
  deny(__NR_tkill);
  deny(__NR_ptrace);
  deny(__NR_process_vm_readv);
  deny(__NR_process_vm_writev);
#ifdef __NR_pidfd_open
  deny(__NR_pidfd_open);
#endif
#ifdef __NR_pidfd_send_signal
  deny(__NR_pidfd_send_signal);
#endif
  deny(__NR_setrlimit);
#ifdef __NR_clone3
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone3, 0, 1);
  stmt(BPF_RET | BPF_K, kNoSys);
#endif
  // clone: allowed only with CLONE_THREAD in its flags (args[0] on every architecture here).
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone, 0, 4);
  stmt(BPF_LD | BPF_W | BPF_ABS, kArg0);
  jump(BPF_JMP | BPF_JSET | BPF_K, CLONE_THREAD, 0, 1);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  stmt(BPF_RET | BPF_K, kDeny);
  // kill(pid, sig) and tgkill(pid, tid, sig): only this process (pid_t is 32 bits: the low word).
  for (long nr : {long(__NR_kill), long(__NR_tgkill)}) {
    jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 4);
    stmt(BPF_LD | BPF_W | BPF_ABS, kArg0);
    jump(BPF_JMP | BPF_JEQ | BPF_K, self, 0, 1);
    stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    stmt(BPF_RET | BPF_K, kDeny);
  }
  // prlimit64(pid, resource, new, old): allowed when new is NULL (both words zero).
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_prlimit64, 0, 6);
  stmt(BPF_LD | BPF_W | BPF_ABS, kArg2);
  jump(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 3);
  stmt(BPF_LD | BPF_W | BPF_ABS, kArg2High);
  jump(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 1);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);

  sock_fprog program{static_cast<unsigned short>(code.size()), code.data()};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return errno;
  if (prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) != 0) return errno;
  return 0;
}

}  // namespace autogdm::host
