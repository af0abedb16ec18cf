#include "vigil/cli/child_process.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <system_error>
#include <thread>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace vigil::cli {

using std::chrono::milliseconds;

struct ChildProcess::Impl {
  pid_t pid = -1;
  bool exited = false;
  int code = 0;
  std::thread reader;  // kCapture: drains the pipe
  mutable std::mutex mutex;
  std::string output;

  /// Reaps the child if it has ended; true then.
  bool reap(bool block) {
    if (exited) return true;
    int status = 0;
    pid_t r;
    while ((r = waitpid(pid, &status, block ? 0 : WNOHANG)) < 0 && errno == EINTR) {
    }
    if (r != pid) return false;
    exited = true;
    code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (reader.joinable()) reader.join();
    return true;
  }
};

ChildProcess::ChildProcess(const std::vector<std::string>& argv, ChildOutput output) : impl_(std::make_unique<Impl>()) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  int fds[2] = {-1, -1};
  if (output == ChildOutput::kCapture) {
    if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(fmt::format("pipe: {}", std::strerror(errno)));
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
  }
  if (output == ChildOutput::kHideStdout || output == ChildOutput::kHideAll)
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  if (output == ChildOutput::kHideAll) posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const int rc = posix_spawn(&impl_->pid, cargv[0], &actions, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (fds[1] >= 0) close(fds[1]);
  if (rc != 0) {
    if (fds[0] >= 0) close(fds[0]);
    throw std::system_error(rc, std::generic_category(), "cannot start " + argv[0]);
  }
  if (fds[0] >= 0)
    impl_->reader = std::thread([impl = impl_.get(), fd = fds[0]] {
      char buf[4096];
      for (ssize_t n; (n = read(fd, buf, sizeof buf)) > 0;) {
        std::lock_guard lock(impl->mutex);
        impl->output.append(buf, static_cast<std::size_t>(n));
      }
      close(fd);
    });
}

ChildProcess::~ChildProcess() {
  if (!impl_->reap(false)) {
    kill(impl_->pid, SIGKILL);
    impl_->reap(true);
  }
}

std::string ChildProcess::output() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->output;
}

bool ChildProcess::wait_for_output(const std::string& text, milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    if (output().find(text) != std::string::npos) return true;
    if (impl_->reap(false)) return output().find(text) != std::string::npos;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return false;
}

void ChildProcess::signal(int sig) {
  if (!impl_->exited) kill(impl_->pid, sig);
}

int ChildProcess::wait(milliseconds limit) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (!impl_->reap(false)) {
    if (std::chrono::steady_clock::now() > until) {
      kill(impl_->pid, SIGKILL);
      impl_->reap(true);
      break;
    }
    std::this_thread::sleep_for(milliseconds(10));
  }
  return impl_->code;
}

int run_child(const std::vector<std::string>& argv, ChildOutput output) {
  std::unique_ptr<ChildProcess> child;
  try {
    child = std::make_unique<ChildProcess>(argv, output);
  } catch (const std::system_error& e) {
    return -e.code().value();
  }
  return child->wait();
}

}  // namespace vigil::cli
