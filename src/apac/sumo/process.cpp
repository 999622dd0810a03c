#include "process.hpp"

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <sstream>
#include <stdexcept>
#include <sys/socket.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

#include <fmt/format.h>
#include <libsumo/libtraci.h>

extern char** environ;

namespace apsolve::apac::sumo {

namespace {

pid_t spawn(const std::string& binary, const std::vector<std::string>& args,
            const std::string& log_path) {
  std::vector<std::string> words{binary};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  // posix_spawnp searches PATH for a bare name, and takes a path with a slash as it is.
  const int rc = posix_spawnp(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw std::runtime_error(fmt::format("cannot start '{}': {} (apt-get install sumo)", binary,
                                         std::strerror(rc)));
  return pid;
}

// A port that was free a moment ago (the kernel's pick for port 0), as libtraci does it.
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("SUMO task: cannot open a socket");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  addr.sin_port = 0;
  socklen_t len = sizeof(addr);
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len) == 0)
    port = ntohs(addr.sin_port);
  ::close(fd);
  if (port <= 0) throw std::runtime_error("SUMO task: no free TCP port");
  return port;
}

}  // namespace

void run_program(const std::string& binary, const std::vector<std::string>& args,
                 const std::string& log_path) {
  const pid_t pid = spawn(binary, args, log_path);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(fmt::format("waiting for '{}' failed", binary));
  const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (rc != 0)
    throw std::runtime_error(fmt::format("SUMO task: '{}' failed (exit {}); its log ({}):\n{}",
                                         binary, rc, log_path, file_tail(log_path)));
}

std::string file_tail(const std::string& path, std::size_t max_chars) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  return text.size() > max_chars ? text.substr(text.size() - max_chars) : text;
}

SumoServer::SumoServer(const std::string& binary, const std::vector<std::string>& args,
                       std::string log_path)
    : log_path_(std::move(log_path)) {
  static std::atomic<unsigned> counter{0};
  label_ = fmt::format("apsolve-sumo-{}-{}", ::getpid(), counter++);
  // Another process may take the port between free_port() and SUMO's bind: then SUMO exits
  // and a new port is tried.
  int port = -1;
  for (int attempt = 0; attempt < 3 && pid_ < 0; ++attempt) {
    port = free_port();
    std::vector<std::string> full = args;
    full.insert(full.end(), {"--remote-port", std::to_string(port)});
    const pid_t pid = spawn(binary, full, log_path_);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(1);
    int status = 0;
    while (true) {
      if (::waitpid(pid, &status, WNOHANG) == pid) break;  // exited: try again or give up
      if (listening(port)) {
        pid_ = pid;
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        throw std::runtime_error(fmt::format("'{}' did not listen on port {} within a minute; "
                                             "its log ({}):\n{}",
                                             binary, port, log_path_, file_tail(log_path_)));
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  if (pid_ < 0)
    throw std::runtime_error(fmt::format("'{}' exited before accepting a TraCI connection; its "
                                         "log ({}):\n{}",
                                         binary, log_path_, file_tail(log_path_)));
  // libtraci prints its connection retries to std::cout; the listening check makes them rare,
  // and they are nobody's business. (A connection that fails for good makes libtraci delete
  // its active connection, another instance's: hence the check rather than blind retries.)
  std::streambuf* const out = std::cout.rdbuf(nullptr);
  try {
    libtraci::Simulation::init(port, 10, "localhost", label_, nullptr);
  } catch (const std::exception& e) {
    std::cout.rdbuf(out);
    std::cout.clear();
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    throw std::runtime_error(fmt::format("cannot connect to '{}' on port {}: {}", binary, port,
                                         e.what()));
  }
  std::cout.rdbuf(out);
  std::cout.clear();
  connected_ = true;
}

Session::Session(const SumoServer& server) {
  sigset_t pipe, pending;
  sigemptyset(&pipe);
  sigaddset(&pipe, SIGPIPE);
  sigpending(&pending);
  pending_before_ = sigismember(&pending, SIGPIPE) == 1;
  pthread_sigmask(SIG_BLOCK, &pipe, &old_mask_);
  libtraci::Simulation::switchConnection(server.label());
}

Session::~Session() {
  sigset_t pipe, pending;
  sigemptyset(&pipe);
  sigaddset(&pipe, SIGPIPE);
  sigpending(&pending);
  if (!pending_before_ && sigismember(&pending, SIGPIPE) == 1) {
    const timespec now{0, 0};
    sigtimedwait(&pipe, nullptr, &now);
  }
  pthread_sigmask(SIG_SETMASK, &old_mask_, nullptr);
}

SumoServer::~SumoServer() {
  if (connected_) {
    try {
      const auto s = session();
      libtraci::Simulation::close();
    } catch (...) {  // a dead server: nothing left to close
    }
  }
  if (pid_ <= 0) return;
  // SUMO exits once its only client has closed; a hung one is killed after two seconds.
  for (int i = 0; i < 1000; ++i) {
    if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
}

void SumoServer::fail(const std::string& what, const std::exception& e) const {
  const std::string log = file_tail(log_path_);
  throw std::runtime_error(fmt::format("SUMO task: {}: {}\nSUMO log ({}):\n{}", what, e.what(),
                                       log_path_, log.empty() ? "(empty)" : log));
}

// Linux lists listening TCP sockets in /proc/net/tcp{,6}: "sl local:PORT remote st ...",
// hex port, state 0A. Without /proc, say yes and let the connection retries wait.
bool SumoServer::listening(int port) const {
  bool readable = false;
  for (const char* file : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(file);
    if (!in) continue;
    readable = true;
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state;
      fields >> slot >> local >> remote >> state;
      const auto colon = local.rfind(':');
      if (colon == std::string::npos || state != "0A") continue;
      if (std::stoi(local.substr(colon + 1), nullptr, 16) == port) return true;
    }
  }
  return !readable;
}

}  // namespace apsolve::apac::sumo
