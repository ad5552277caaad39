#pragma once

// The system-call policies of a plug-in's process (autogdm-plugin-host's worker), installed last,
// just before the library is loaded or the program started, so code that runs at load time is
// under it too. A seccomp filter (seccomp(2), classic BPF) that is closed by default: a system
// call not on the allow-list below fails with EPERM (clone3 with ENOSYS, so that glibc falls back
// to clone, whose flags can be checked). Both policies refuse:
//  - signals to other processes: kill, tgkill, rt_sigqueueinfo and rt_tgsigqueueinfo only aimed at
//    this process itself for a library (raise(), abort() keep working); tkill, pidfd_open,
//    pidfd_send_signal and pidfd_getfd never;
//  - others' memory: ptrace, process_vm_readv, process_vm_writev (and /proc/PID/mem is out of
//    reach of the file rules, confinement.hpp);
//  - leaving the run: setsid, prctl other than naming threads and reading its own state
//    (PR_SET_PDEATHSIG, PR_SET_DUMPABLE, PR_SET_CHILD_SUBREAPER refused), unshare, setns, mount,
//    chroot, new namespaces through clone, raised limits (setrlimit; prlimit64 with a new value);
//  - memory no limit counts: memfd_create, SysV shared memory (shmget, shmat), and shared
//    anonymous mappings (mmap with MAP_SHARED | MAP_ANONYMOUS); RLIMIT_DATA counts the private
//    ones, the run directory's size bounds shared file mappings;
//  - everything else a controller has no use for (io_uring, bpf, perf_event_open, keyctl,
//    userfaultfd, module loading, setuid and friends, ...).
// The library policy also refuses new processes (fork, vfork, clone without CLONE_THREAD; threads
// stay allowed), other programs (execve, execveat) and sockets. The program policy (exec: and
// confined py: controllers, whose shells and interpreters start processes) allows those: what it
// starts lives in the run's PID and network namespaces and under the same filter.
// System calls of another ABI than this build's (x32, or 32-bit calls on a 64-bit kernel) are
// refused as a whole, so the filter cannot be side-stepped by calling through them.
// PR_SET_NO_NEW_PRIVS is set first (required for an unprivileged filter; it also keeps set-uid
// programs from gaining rights).
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sched.h>
#include <sys/mman.h>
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

enum class Policy { kLibrary, kProgram };

// The system calls both policies allow without looking at their arguments.
inline std::vector<long> common_system_calls() {
  std::vector<long> nr = {
      __NR_read,
      __NR_write,
      __NR_readv,
      __NR_writev,
      __NR_pread64,
      __NR_pwrite64,
      __NR_preadv,
      __NR_pwritev,
      __NR_close,
      __NR_fstat,
      __NR_newfstatat,
      __NR_statx,
      __NR_lseek,
      __NR_munmap,
      __NR_mprotect,
      __NR_mremap,
      __NR_madvise,
      __NR_brk,
      __NR_msync,
      __NR_mincore,
      __NR_rt_sigaction,
      __NR_rt_sigprocmask,
      __NR_rt_sigreturn,
      __NR_rt_sigpending,
      __NR_rt_sigtimedwait,
      __NR_rt_sigsuspend,
      __NR_sigaltstack,
      __NR_futex,
      __NR_nanosleep,
      __NR_clock_nanosleep,
      __NR_clock_gettime,
      __NR_clock_getres,
      __NR_gettimeofday,
      __NR_getpid,
      __NR_gettid,
      __NR_getppid,
      __NR_getuid,
      __NR_geteuid,
      __NR_getgid,
      __NR_getegid,
      __NR_getresuid,
      __NR_getresgid,
      __NR_getgroups,
      __NR_getpgid,
      __NR_getsid,
      __NR_getrandom,
      __NR_openat,
      __NR_faccessat,
      __NR_readlinkat,
      __NR_getcwd,
      __NR_getdents64,
      __NR_fcntl,
      __NR_dup,
      __NR_dup3,
      __NR_pipe2,
      __NR_ppoll,
      __NR_pselect6,
      __NR_epoll_create1,
      __NR_epoll_ctl,
      __NR_epoll_pwait,
      __NR_eventfd2,
      __NR_exit,
      __NR_exit_group,
      __NR_sched_yield,
      __NR_sched_getaffinity,
      __NR_sched_setaffinity,
      __NR_sched_getparam,
      __NR_sched_getscheduler,
      __NR_sched_get_priority_max,
      __NR_sched_get_priority_min,
      __NR_set_robust_list,
      __NR_get_robust_list,
      __NR_set_tid_address,
      __NR_uname,
      __NR_sysinfo,
      __NR_getrusage,
      __NR_times,
      __NR_getrlimit,
      __NR_mkdirat,
      __NR_unlinkat,
      __NR_renameat,
      __NR_renameat2,
      __NR_ftruncate,
      __NR_truncate,
      __NR_fsync,
      __NR_fdatasync,
      __NR_ioctl,
      __NR_chdir,
      __NR_fchdir,
      __NR_umask,
      __NR_fadvise64,
      __NR_flock,
      __NR_statfs,
      __NR_fstatfs,
      __NR_setitimer,
      __NR_getitimer,
      __NR_timer_create,
      __NR_timer_settime,
      __NR_timer_gettime,
      __NR_timer_getoverrun,
      __NR_timer_delete,
      __NR_timerfd_create,
      __NR_timerfd_settime,
      __NR_timerfd_gettime,
      __NR_signalfd4,
      __NR_restart_syscall,
      __NR_membarrier,
      __NR_getcpu,
      __NR_capget,
      __NR_fchmod,
      __NR_fchmodat,
      __NR_utimensat,
      __NR_wait4,
      __NR_waitid,
      __NR_copy_file_range,
      __NR_sendfile,
      __NR_splice,
      __NR_tee,
      __NR_sync_file_range,
      __NR_fallocate,
      __NR_sched_getattr,
      __NR_symlinkat,
      __NR_linkat,
      __NR_fgetxattr,
      __NR_getxattr,
      __NR_lgetxattr,
      __NR_flistxattr,
      __NR_listxattr,
      __NR_llistxattr,
      __NR_close_range,
#ifdef __NR_rseq
      __NR_rseq,
#endif
#ifdef __NR_faccessat2
      __NR_faccessat2,
#endif
#ifdef __NR_epoll_pwait2
      __NR_epoll_pwait2,
#endif
#ifdef __NR_futex_waitv
      __NR_futex_waitv,
#endif
#ifdef __NR_openat2
      __NR_openat2,
#endif
  };
#if defined(__x86_64__)
  for (long x : {__NR_open,       __NR_stat,       __NR_lstat, __NR_access, __NR_readlink,
                 __NR_poll,       __NR_select,     __NR_dup2,  __NR_pipe,   __NR_epoll_create,
                 __NR_epoll_wait, __NR_eventfd,    __NR_mkdir, __NR_rmdir,  __NR_unlink,
                 __NR_rename,     __NR_arch_prctl, __NR_alarm, __NR_pause,  __NR_getdents,
                 __NR_getpgrp,    __NR_creat,      __NR_chmod, __NR_time,   __NR_signalfd,
                 __NR_symlink,    __NR_link,       __NR_utime, __NR_utimes, __NR_futimesat})
    nr.push_back(x);
#endif
  return nr;
}

// What the program policy adds: processes, programs and local sockets, all inside the run.
inline std::vector<long> program_system_calls() {
  std::vector<long> nr = {__NR_execve,      __NR_execveat,    __NR_setpgid,    __NR_socket,
                          __NR_socketpair,  __NR_bind,        __NR_connect,    __NR_listen,
                          __NR_accept4,     __NR_sendto,      __NR_recvfrom,   __NR_sendmsg,
                          __NR_recvmsg,     __NR_shutdown,    __NR_getsockopt, __NR_setsockopt,
                          __NR_getsockname, __NR_getpeername, __NR_sendmmsg,   __NR_recvmmsg};
#if defined(__x86_64__)
  for (long x : {__NR_fork, __NR_vfork, __NR_accept}) nr.push_back(x);
#endif
  return nr;
}

// Builds the filter for `policy` in a process whose id is `self`. Exposed for the tests.
inline std::vector<sock_filter> policy_program(Policy policy, uint32_t self) {
  std::vector<sock_filter> code;
  auto stmt = [&](uint16_t c, uint32_t k) { code.push_back(BPF_STMT(c, k)); };
  auto jump = [&](uint16_t c, uint32_t k, uint8_t yes, uint8_t no) {
    code.push_back(BPF_JUMP(c, k, yes, no));
  };
  const uint32_t kAllow = SECCOMP_RET_ALLOW;
  const uint32_t kDeny = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
  const uint32_t kNoSys = SECCOMP_RET_ERRNO | (ENOSYS & SECCOMP_RET_DATA);
  auto arg_low = [](int k) { return uint32_t(offsetof(seccomp_data, args) + 8 * k); };
  auto load_nr = [&] { stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr)); };

  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch));
  jump(BPF_JMP | BPF_JEQ | BPF_K, kAuditArch, 1, 0);
  stmt(BPF_RET | BPF_K, kDeny);
  load_nr();
#ifdef __X32_SYSCALL_BIT
  jump(BPF_JMP | BPF_JGE | BPF_K, __X32_SYSCALL_BIT, 0, 1);
  stmt(BPF_RET | BPF_K, kDeny);
#endif
  // Each rule: "if nr == N, then ... (return)"; a rule not taken leaves nr loaded.
  for (long nr : common_system_calls()) {
    jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 1);
    stmt(BPF_RET | BPF_K, kAllow);
  }
  if (policy == Policy::kProgram) {
    for (long nr : program_system_calls()) {
      jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 1);
      stmt(BPF_RET | BPF_K, kAllow);
    }
  }
#ifdef __NR_clone3
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone3, 0, 1);
  stmt(BPF_RET | BPF_K, kNoSys);
#endif
  // clone: a library only with CLONE_THREAD; a program anything but new namespaces.
  constexpr uint32_t kNamespaces = CLONE_NEWNS | CLONE_NEWUSER | CLONE_NEWPID | CLONE_NEWNET |
                                   CLONE_NEWIPC | CLONE_NEWUTS | CLONE_NEWCGROUP;
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone, 0, 4);
  stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(0));
  if (policy == Policy::kLibrary)
    jump(BPF_JMP | BPF_JSET | BPF_K, CLONE_THREAD, 0, 1);
  else
    jump(BPF_JMP | BPF_JSET | BPF_K, kNamespaces, 1, 0);
  stmt(BPF_RET | BPF_K, kAllow);
  stmt(BPF_RET | BPF_K, kDeny);
  // Signals: a library only to itself (its pid is the first argument of all four). A program's
  // processes signal each other inside the run's PID namespace; bench, its reaper and every
  // other process are outside it (and outside the file rules' signal scope where the kernel has
  // one), so the calls are allowed there and refused where no namespace could be made.
  for (long nr : {long(__NR_kill), long(__NR_tgkill), long(__NR_rt_sigqueueinfo),
                  long(__NR_rt_tgsigqueueinfo)}) {
    if (policy == Policy::kProgram && self == 0) {
      jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 1);
      stmt(BPF_RET | BPF_K, kAllow);
      continue;
    }
    jump(BPF_JMP | BPF_JEQ | BPF_K, uint32_t(nr), 0, 4);
    stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(0));
    jump(BPF_JMP | BPF_JEQ | BPF_K, self, 0, 1);
    stmt(BPF_RET | BPF_K, kAllow);
    stmt(BPF_RET | BPF_K, kDeny);
  }
  // prlimit64(pid, resource, new, old): allowed when new is NULL (both words zero).
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_prlimit64, 0, 6);
  stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(2));
  jump(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 3);
  stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(2) + 4);
  jump(BPF_JMP | BPF_JEQ | BPF_K, 0, 0, 1);
  stmt(BPF_RET | BPF_K, kAllow);
  stmt(BPF_RET | BPF_K, kDeny);
  // mmap(addr, length, prot, flags, fd, offset): no shared anonymous memory (MAP_SHARED and
  // MAP_SHARED_VALIDATE both have the low bit of the mapping type set; MAP_PRIVATE does not).
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_mmap, 0, 5);
  stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(3));
  stmt(BPF_ALU | BPF_AND | BPF_K, MAP_ANONYMOUS | MAP_SHARED);
  jump(BPF_JMP | BPF_JEQ | BPF_K, MAP_ANONYMOUS | MAP_SHARED, 0, 1);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_RET | BPF_K, kAllow);
  // prctl(option, ...): naming threads and reading its own state.
  const uint32_t kPrSetVma = 0x53564d41;
  std::vector<uint32_t> prctl_allowed = {
      PR_SET_NAME,      PR_GET_NAME,       PR_GET_DUMPABLE,
      PR_GET_PDEATHSIG, PR_CAPBSET_READ,   PR_GET_NO_NEW_PRIVS,
      PR_GET_SECCOMP,   PR_GET_TIMERSLACK, PR_GET_CHILD_SUBREAPER,
      kPrSetVma};
  jump(BPF_JMP | BPF_JEQ | BPF_K, __NR_prctl, 0, uint8_t(prctl_allowed.size() + 3));
  stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(0));
  for (size_t k = 0; k < prctl_allowed.size(); ++k)
    jump(BPF_JMP | BPF_JEQ | BPF_K, prctl_allowed[k], uint8_t(prctl_allowed.size() - k), 0);
  stmt(BPF_RET | BPF_K, kDeny);
  stmt(BPF_RET | BPF_K, kAllow);
  stmt(BPF_RET | BPF_K, kDeny);  // everything else
  return code;
}

// Installs the policy for the calling process (and every thread and child it starts later).
// `self_pid`: the pid a library may signal (its own); 0 for a program inside a PID namespace of
// its own, whose signals cannot reach outside it; for a program without one, its own pid too.
// Returns 0, or the errno of the failing prctl; on an architecture without a filter, ENOSYS.
inline int install_policy(Policy policy, uint32_t self_pid) {
  if (kAuditArch == 0) return ENOSYS;
  std::vector<sock_filter> code = policy_program(policy, self_pid);
  sock_fprog program{static_cast<unsigned short>(code.size()), code.data()};
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) return errno;
  if (prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) != 0) return errno;
  return 0;
}

}  // namespace autogdm::host
