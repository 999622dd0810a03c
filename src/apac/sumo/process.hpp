// Child processes for the SUMO task: running netgenerate, and one `sumo` TraCI server per
// task instance, reached through a labelled libtraci connection. libtraci keeps one global
// "active" connection, so every block of TraCI calls runs inside a Session of its server.
#pragma once
#include <csignal>
#include <string>
#include <sys/types.h>
#include <vector>

namespace apsolve::apac::sumo {

// Runs `binary args...` with stdout and stderr written to `log_path`; waits for it. Throws
// std::runtime_error when the binary cannot be started or exits non-zero (quoting its log).
void run_program(const std::string& binary, const std::vector<std::string>& args,
                 const std::string& log_path);

// The last `max_chars` characters of a file ("" when unreadable), for error messages.
std::string file_tail(const std::string& path, std::size_t max_chars = 2000);

class SumoServer;

// While it lives: the server's connection is libtraci's active one, and SIGPIPE is blocked in
// this thread, so that writing to a dead SUMO is an exception (libtraci's), not the end of
// the process; a SIGPIPE raised meanwhile is consumed.
class Session {
public:
  explicit Session(const SumoServer& server);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

private:
  sigset_t old_mask_;
  bool pending_before_ = false;
};

class SumoServer {
public:
  // Starts `binary args... --remote-port P` (its output to `log_path`), waits until it
  // listens and connects to it under a label of its own. Throws std::runtime_error with the
  // tail of SUMO's log when SUMO exits or does not listen within a minute.
  SumoServer(const std::string& binary, const std::vector<std::string>& args,
             std::string log_path);
  ~SumoServer();  // closes the connection (SUMO then exits) and reaps the process
  SumoServer(const SumoServer&) = delete;
  SumoServer& operator=(const SumoServer&) = delete;

  [[nodiscard]] Session session() const { return Session(*this); }
  const std::string& label() const { return label_; }
  const std::string& log_path() const { return log_path_; }
  pid_t pid() const { return pid_; }
  // `what`, SUMO's message and the tail of SUMO's log, as one error.
  [[noreturn]] void fail(const std::string& what, const std::exception& e) const;

private:
  bool listening(int port) const;

  std::string log_path_;
  std::string label_;
  pid_t pid_ = -1;
  bool connected_ = false;
};

}  // namespace apsolve::apac::sumo
