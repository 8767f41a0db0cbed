#include "handtrack/util/isolate.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>

#include "handtrack/util/error.h"

// Declared by the sanitizer runtimes (ASan, UBSan); absent otherwise.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void))
    __attribute__((weak));

namespace handtrack {
namespace {

constexpr int kFailedExit = 3;
constexpr int kSanitizerExit = 86;
constexpr size_t kMaxMessage = 1 << 16;

void SanitizerDied() { _exit(kSanitizerExit); }

void WriteAll(int fd, const std::string& s) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = write(fd, s.data() + done, s.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += size_t(n);
  }
}

[[noreturn]] void RunChild(const std::function<void()>& work, int fd,
                           pid_t parent) {
  // The child ends with its parent (a killed tool leaves no reader behind).
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (getppid() != parent) _exit(kFailedExit);
  // A sanitizer report here is the child's end, not the caller's (and not
  // a fuzzer's finding: libFuzzer's own death callback is replaced).
  if (__sanitizer_set_death_callback) {
    __sanitizer_set_death_callback(SanitizerDied);
  }
  for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) signal(sig, SIG_DFL);
  const int null = open("/dev/null", O_WRONLY | O_CLOEXEC);
  if (null >= 0) {
    dup2(null, STDOUT_FILENO);
    dup2(null, STDERR_FILENO);
  }
  try {
    work();
  } catch (const std::exception& e) {
    WriteAll(fd, e.what());
    _exit(kFailedExit);
  } catch (...) {
    WriteAll(fd, "unknown exception");
    _exit(kFailedExit);
  }
  _exit(0);
}

}  // namespace

IsolatedResult RunIsolated(const std::function<void()>& work,
                           double timeout_s) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    HT_THROW("cannot start a checking process: pipe failed (",
             std::strerror(errno), ")");
  }
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int err = errno;
    close(fds[0]);
    close(fds[1]);
    HT_THROW("cannot start a checking process: fork failed (",
             std::strerror(err), ")");
  }
  if (pid == 0) {
    close(fds[0]);
    RunChild(work, fds[1], parent);
  }
  close(fds[1]);

  using Clock = std::chrono::steady_clock;
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(
                         std::chrono::duration<double>(timeout_s));
  std::string message;
  bool timed_out = false;
  for (;;) {
    int wait_ms = -1;
    if (timeout_s > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - Clock::now());
      if (left.count() <= 0) {
        timed_out = true;
        break;
      }
      wait_ms = int(std::min<long long>(left.count() + 1, 1 << 30));
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = poll(&p, 1, wait_ms);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) break;
    if (r == 0) continue;  // the deadline is checked above
    char buffer[4096];
    const ssize_t n = read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // EOF: the child has exited (or closed the pipe)
    if (message.size() < kMaxMessage) message.append(buffer, size_t(n));
  }
  close(fds[0]);
  if (timed_out) kill(pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }

  IsolatedResult result;
  if (timed_out) {
    result.status = IsolatedResult::Status::kTimedOut;
    result.message = StrCat("did not finish in ", timeout_s, " s");
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    result.status = IsolatedResult::Status::kOk;
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == kFailedExit) {
    result.status = IsolatedResult::Status::kFailed;
    result.message = message;
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == kSanitizerExit) {
    result.status = IsolatedResult::Status::kCrashed;
    result.message = "a sanitizer report (memory error)";
  } else if (WIFSIGNALED(status)) {
    result.status = IsolatedResult::Status::kCrashed;
    result.message = StrCat("signal ", WTERMSIG(status), " (",
                            strsignal(WTERMSIG(status)), ")");
  } else {
    result.status = IsolatedResult::Status::kCrashed;
    result.message = StrCat("exit code ", WEXITSTATUS(status));
  }
  return result;
}

}  // namespace handtrack
